"""dfgym.danger_field against independent computations of eq 1-7."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, quad_vec

from dfgym import _field_kernel
from dfgym.danger_field import DangerFieldParams, danger_field, field_into

PAPER = dict(lambda1=2.0, lambda2=2.0, lambda3=1.0)
EXPONENTS = [(2.0, 2.0, 1.0), (3.0, 2.0, 1.0), (2.0, 3.0, 2.0), (2.5, 2.5, 1.5)]
"""The paper's (lambda1, lambda2, lambda3) and three others."""


def elementary(params, r_j, r_s, v_s):
    """eq 1 and eq 2, straight from the paper."""
    d = r_j - r_s
    dist, speed = np.linalg.norm(d), np.linalg.norm(v_s)
    sdf = 1.0 / (params.eps + dist**params.lambda1)
    ddf = speed ** (params.lambda2 - 1) * (dist * speed + d @ v_s) / (params.eps + dist ** (params.lambda3 + 1))
    return sdf, ddf


def quad_field(params, a, b, ja, jb, qd, points):
    """eq 3 by scipy's adaptive quadrature, summed over links."""
    sdf, ddf = np.zeros(len(points)), np.zeros(len(points))
    for j, r_j in enumerate(points):
        for al, bl, jal, jbl in zip(a, b, ja, jb):
            va, vb = jal @ qd, jbl @ qd

            def integrand(s, k):
                return elementary(params, r_j, al + s * (bl - al), va + s * (vb - va))[k]

            kinks = _kinks(r_j, al, bl, va, vb)
            for k, out in ((0, sdf), (1, ddf)):
                out[j] += quad(integrand, 0.0, 1.0, args=(k,), epsabs=0.0, epsrel=1e-13, limit=400, points=kinks)[0]
    return sdf, ddf


def _kinks(r_j, a, b, va, vb):
    """The point's projection on the segment and the slowest point, where inside (0, 1)."""
    u, w = b - a, vb - va
    found = [x for x in ((r_j - a) @ u / (u @ u), -(va @ w) / max(w @ w, 1e-300)) if 0 < x < 1]
    return sorted(found) or None


def closed_form_sdf(eps, a, b, points):
    """Static field for lambda1 = 2: int_0^1 ds / (eps + |d0 - s u|^2) by the arctan formula."""
    out = np.zeros(len(points))
    for al, bl in zip(a, b):
        u = bl - al
        d0 = points - al
        l2, d0u = u @ u, d0 @ u
        k = np.sqrt(np.sum(np.cross(d0, u) ** 2, axis=1) + eps * l2)  # sqrt(l2 (eps + |d0|^2) - d0u^2)
        out += (np.arctan((l2 - d0u) / k) + np.arctan(d0u / k)) / k
    return out


def quad_gradients(params, a, b, ja, jb, qd, r_j):
    """dSDF/dq and dDDF/dqd at one point (eq 1 and eq 5) by adaptive vector quadrature."""
    l1, l2, l3, eps = params.lambda1, params.lambda2, params.lambda3, params.eps
    total = np.zeros((2, ja.shape[2]))
    for al, bl, jal, jbl in zip(a, b, ja, jb):
        va, vb = jal @ qd, jbl @ qd

        def integrand(s):
            d, v = r_j - al - s * (bl - al), va + s * (vb - va)
            dist, speed = np.linalg.norm(d), np.linalg.norm(v)
            inv3 = 1 / (eps + dist ** (l3 + 1))
            f = l1 * dist ** (l1 - 2) / (eps + dist**l1) ** 2  # dSDF_e/dr_s = f d
            alpha = speed ** (l2 - 2) * (l2 * dist + (l2 - 1) * (d @ v / speed if speed > 0 else 0.0)) * inv3
            jac = (1 - s) * jal + s * jbl
            return np.stack([f * d @ jac, (alpha * v + speed ** (l2 - 1) * inv3 * d) @ jac])

        kinks = _kinks(r_j, al, bl, va, vb)
        total += quad_vec(integrand, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, points=kinks, limit=2000)[0]
    return total


def segment_distance(a, b, points):
    """Distance of each point from the nearest segment."""
    u = b - a
    s = np.clip(np.einsum("lk,mlk->ml", u, points[:, None] - a) / np.sum(u * u, axis=1), 0, 1)
    nearest = a + s[..., None] * u
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def random_case(rng, n_links=3, n_points=4, n_joints=4, scale=1.0):
    """A random chain of segments with random endpoint Jacobians and velocities."""
    joints = np.cumsum(rng.normal(scale=0.6 * scale, size=(n_links + 1, 3)), axis=0)
    a, b = joints[:-1], joints[1:]
    ja = rng.normal(size=(n_links, 3, n_joints))
    jb = rng.normal(size=(n_links, 3, n_joints))
    qd = rng.normal(size=n_joints)
    points = joints.mean(axis=0) + rng.normal(scale=0.8 * scale, size=(n_points, 3))
    return a, b, ja, jb, qd, points


def far_cases(seed, count, min_distance=0.02):
    rng = np.random.default_rng(seed)
    while count:
        case = random_case(rng)
        if segment_distance(case[0], case[1], case[5]).min() >= min_distance:
            count -= 1
            yield rng, case


def random_chain(rng):
    """1-4 segments of 1 cm to 2.5 m (log-uniform) in random directions, 4 joints, and points
    at least 2 cm from every segment (None if all fell closer)."""
    n_links = rng.integers(1, 5)
    steps = rng.normal(size=(n_links, 3))
    steps *= np.exp(rng.uniform(np.log(0.01), np.log(2.5), n_links))[:, None] / np.linalg.norm(steps, axis=1)[:, None]
    joints = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    points = joints.mean(axis=0) + rng.normal(size=(4, 3)) * rng.uniform(0.02, 1.5)
    a, b = joints[:-1], joints[1:]
    points = points[segment_distance(a, b, points) >= 0.02]
    jacobians = rng.normal(size=(2, n_links, 3, 4))
    return (a, b, *jacobians, rng.normal(size=4), points) if len(points) else None


def random_planar(rng, robot):
    """A planar-arm configuration (links through the base: v_s = 0 at a) and points in its
    plane at least 2 cm from the links (None if all fell closer)."""
    kin = robot.kinematics(rng.uniform(-3, 3, 2))
    points = np.c_[rng.uniform(-2.2, 2.2, (4, 2)) * rng.uniform(0.05, 1.0), np.zeros(4)]
    points = points[segment_distance(kin.a, kin.b, points) >= 0.02]
    return (kin.a, kin.b, kin.ja, kin.jb, rng.normal(size=2), points) if len(points) else None


def worst_errors(params, case):
    """Largest errors against scipy: SDF and DDF relative; the gradients relative to the
    largest entry of their row (point)."""
    res = danger_field(params, *case)
    sdf, ddf = quad_field(params, *case)
    grads = np.array([quad_gradients(params, *case[:5], r_j) for r_j in case[5]])
    rows = [np.abs(res.grad_sdf - grads[:, 0]) / np.abs(grads[:, 0]).max(axis=1, keepdims=True),
            np.abs(res.ddf_dqd - grads[:, 1]) / np.abs(grads[:, 1]).max(axis=1, keepdims=True)]
    return max(np.max(np.abs(res.sdf - sdf) / sdf), np.max(np.abs(res.ddf - ddf) / ddf), *(r.max() for r in rows))


@pytest.mark.parametrize("geometry", ["chain", "planar"])
@pytest.mark.parametrize("lambdas", EXPONENTS, ids=str)
def test_matches_adaptive_quadrature(lambdas, geometry):
    """SDF, DDF, dSDF/dq and dDDF/dqd to 1e-6 of scipy's adaptive quadrature, eps in [1e-3, 1]."""
    from dfgym.models import load_robot

    rng = np.random.default_rng([int(10 * x) for x in lambdas] + [geometry == "planar"])
    robot = load_robot("planar2dof")
    checked = 0
    while checked < 12:
        case = random_chain(rng) if geometry == "chain" else random_planar(rng, robot)
        if case is not None:
            checked += 1
            params = DangerFieldParams(np.exp(rng.uniform(np.log(1e-3), 0.0)), *lambdas)
            assert worst_errors(params, case) <= 1e-6


def test_static_field_matches_closed_form():
    rng = np.random.default_rng(3)
    for eps in (1e-3, 0.1, 1.0):
        params = DangerFieldParams(eps=eps, **PAPER)
        for _ in range(20):
            a, b, ja, jb, qd, points = random_case(rng, scale=rng.uniform(0.05, 2.0))
            res = danger_field(params, a, b, ja, jb, qd, points)
            exact = closed_form_sdf(eps, a, b, points)
            far = segment_distance(a, b, points) >= 0.02
            np.testing.assert_allclose(res.sdf[far], exact[far], rtol=1e-6)
            np.testing.assert_allclose(res.sdf, exact, rtol=1e-3)  # near and on segments too


def test_grad_sdf_matches_finite_differences():
    """Affine geometry a(q) = a0 + ja q, b(q) = b0 + jb q makes ja, jb the exact Jacobians."""
    params = DangerFieldParams(eps=0.05, **PAPER)
    step = 1e-6
    for _, (a, b, ja, jb, qd, points) in far_cases(seed=11, count=10, min_distance=0.05):
        res = danger_field(params, a, b, ja, jb, qd, points)
        fd = np.empty_like(res.grad_sdf)
        for i in range(ja.shape[2]):
            dq = np.zeros(ja.shape[2])
            dq[i] = step
            plus = danger_field(params, a + ja @ dq, b + jb @ dq, ja, jb, qd, points).sdf
            minus = danger_field(params, a - ja @ dq, b - jb @ dq, ja, jb, qd, points).sdf
            fd[:, i] = (plus - minus) / (2 * step)
        np.testing.assert_allclose(res.grad_sdf, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_ddf_dqd_matches_finite_differences():
    params = DangerFieldParams(eps=0.05, **PAPER)
    step = 1e-6
    for _, (a, b, ja, jb, qd, points) in far_cases(seed=12, count=10, min_distance=0.05):
        res = danger_field(params, a, b, ja, jb, qd, points)
        fd = np.empty_like(res.ddf_dqd)
        for i in range(len(qd)):
            dqd = np.zeros(len(qd))
            dqd[i] = step
            plus = danger_field(params, a, b, ja, jb, qd + dqd, points).ddf
            minus = danger_field(params, a, b, ja, jb, qd - dqd, points).ddf
            fd[:, i] = (plus - minus) / (2 * step)
        np.testing.assert_allclose(res.ddf_dqd, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("lambda2", [2.0, 2.7, 4.0])
def test_theorem_3_1(lambda2):
    """eq 7: dDF/dqd . qd = lambda2 DDF at every point, near segments too."""
    rng = np.random.default_rng(int(lambda2 * 10))
    params = DangerFieldParams(eps=0.01, lambda2=lambda2)
    for _ in range(50):
        a, b, ja, jb, qd, points = random_case(rng, scale=rng.uniform(0.05, 2.0))
        res = danger_field(params, a, b, ja, jb, qd, points)
        np.testing.assert_allclose(res.ddf_dqd @ qd, lambda2 * res.ddf, rtol=1e-10, atol=1e-12 * res.ddf.max())


@pytest.mark.parametrize("lambdas", EXPONENTS + [(2.0, 2.7, 1.0), (2.0, 4.0, 1.0)])
def test_theorem_3_1_against_quadrature(lambdas):
    """eq 7 with an independent side: DDF by scipy's quadrature of eq 2 = dDDF/dqd . qd / lambda2."""
    params = DangerFieldParams(0.02, *lambdas)
    for _, case in far_cases(seed=int(sum(lambdas) * 10), count=4):
        res = danger_field(params, *case)
        _, ddf = quad_field(params, *case)
        np.testing.assert_allclose(res.ddf_dqd @ case[4] / lambdas[1], ddf, rtol=1e-6)


def test_zero_velocity_gives_zero_kinetic_field():
    """Note 3: dDDF/dqd is 0 where v_s = 0."""
    a, b, ja, jb, _, points = random_case(np.random.default_rng(5))
    res = danger_field(DangerFieldParams(eps=0.1), a, b, ja, jb, np.zeros(ja.shape[2]), points)
    assert np.all(res.ddf == 0.0) and np.all(res.ddf_dqd == 0.0)
    assert np.all(np.isfinite(res.grad_sdf)) and np.all(res.sdf > 0)


def test_moving_away_and_towards():
    """eq 2: DDF is 0 where the link moves straight away from the point, largest moving towards it."""
    params = DangerFieldParams(eps=0.1)
    a, b = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    jac = np.eye(3)[None]  # qd is the (uniform) velocity of the segment
    on_axis, beside = np.array([[-1.0, 0.0, 0.0]]), np.array([[0.5, -1.0, 0.0]])
    away = danger_field(params, a, b, jac, jac, np.array([1.0, 0, 0]), on_axis).ddf[0]
    towards = danger_field(params, a, b, jac, jac, np.array([-1.0, 0, 0]), on_axis).ddf[0]
    assert away == pytest.approx(0.0, abs=1e-14)
    # towards: int 2 (1 + s) / (eps + (1 + s)^2) ds = log(eps + 4) - log(eps + 1)
    assert towards == pytest.approx(np.log(params.eps + 4) - np.log(params.eps + 1), rel=1e-8)
    side = [danger_field(params, a, b, jac, jac, v, beside).ddf[0] for v in np.eye(3)]
    assert danger_field(params, a, b, jac, jac, np.array([0, -1.0, 0]), beside).ddf[0] > side[0] > 0


def test_batched_matches_single():
    rng = np.random.default_rng(9)
    params = DangerFieldParams(eps=0.02)
    cases = [random_case(rng) for _ in range(5)]
    stacked = [np.stack(x) for x in zip(*cases)]
    for batch_points in (stacked[5], stacked[5][0]):
        res = danger_field(params, *stacked[:5], batch_points)
        for i, case in enumerate(cases):
            points = case[5] if batch_points.ndim == 3 else stacked[5][0]
            one = danger_field(params, *case[:5], points)
            for name in ("sdf", "ddf", "grad_sdf", "ddf_dqd"):
                np.testing.assert_allclose(getattr(res, name)[i], getattr(one, name), rtol=1e-12, atol=1e-14)
    assert res.sdf.shape == (5, 4) and res.grad_sdf.shape == (5, 4, 4)


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    eps=st.floats(1e-4, 10.0),
    lambdas=st.tuples(st.floats(2.0, 4.0), st.floats(2.0, 4.0), st.floats(1.0, 3.0)),
    scale=st.floats(1e-3, 10.0),
    n_links=st.integers(1, 7),
    n_points=st.integers(1, 6),
)
def test_properties_over_random_geometry(seed, eps, lambdas, scale, n_links, n_points):
    rng = np.random.default_rng(seed)
    case = random_case(rng, n_links=n_links, n_points=n_points, scale=scale)
    params = DangerFieldParams(eps, *lambdas)
    res = danger_field(params, *case)
    for value in (res.sdf, res.ddf, res.grad_sdf, res.ddf_dqd):
        assert np.all(np.isfinite(value))
    assert np.all(res.sdf > 0) and np.all(res.ddf >= 0) and np.all(res.df >= 0)
    assert np.all(res.sdf <= n_links / eps * (1 + 1e-12))  # SDF_e <= 1/eps
    qd = case[4]
    np.testing.assert_allclose(res.ddf_dqd @ qd, lambdas[1] * res.ddf, rtol=1e-9, atol=1e-12 * (1 + res.ddf.max()))


def test_points_on_segments_are_finite():
    a, b = np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.array([[1.0, 0, 0], [1.0, 1.0, 0]])
    ja = np.random.default_rng(0).normal(size=(2, 3, 2))
    points = np.array([[0.0, 0, 0], [0.5, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0], [1.0, 0.5, 1e-9]])
    res = danger_field(DangerFieldParams(eps=1e-3), a, b, ja, ja, np.array([1.0, -2.0]), points)
    assert all(np.all(np.isfinite(x)) for x in (res.sdf, res.ddf, res.grad_sdf, res.ddf_dqd))
    assert np.all(res.sdf <= 2 / 1e-3)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(eps=0.0), "eps"),
        (dict(eps=-1.0), "eps"),
        (dict(eps=float("nan")), "eps"),
        (dict(eps=0.1, lambda1=1.9), "lambda1"),
        (dict(eps=0.1, lambda2=1.0), "lambda2"),
        (dict(eps=0.1, lambda3=0.5), "lambda3"),
        (dict(eps="x"), "eps"),
    ],
)
def test_bad_params(kwargs, name):
    with pytest.raises(ValueError, match=name):
        DangerFieldParams(**kwargs)


def test_bad_arrays():
    a, b, ja, jb, qd, points = random_case(np.random.default_rng(1))
    params = DangerFieldParams(eps=0.1)
    good = dict(a=a, b=b, ja=ja, jb=jb, qd=qd, points=points)
    bad = {
        "a": [a[:, :2], a[0]],
        "b": [b[:-1], b[:, :2]],
        "ja": [ja[..., :-1], ja[:-1]],
        "jb": [jb[:, :2], jb[..., None]],
        "qd": [qd[:-1], qd[None]],
        "points": [points[:, :2], points[0]],
    }
    for name, values in bad.items():
        for value in values:
            with pytest.raises(ValueError, match=name):
                danger_field(params, **{**good, name: value})
        for poison in (np.nan, np.inf):
            value = np.array(good[name], dtype=float)
            value.flat[-1] = poison
            with pytest.raises(ValueError, match=f"{name} must be finite"):
                danger_field(params, **{**good, name: value})
    with pytest.raises(ValueError, match="params"):
        danger_field({"eps": 0.1}, a, b, ja, jb, qd, points)
    with pytest.raises(ValueError, match="qd"):
        danger_field(params, a, b, ja, jb, np.array(["a", "b", "c", "d"]), points)


def test_planar_arm_configurations():
    """The planar arm: links through the base (v_s = 0 at a), points in the arm's plane."""
    from dfgym.models import load_robot

    robot = load_robot("planar2dof")
    rng = np.random.default_rng(21)
    step = 1e-6
    for eps in (0.01, 0.1):
        params = DangerFieldParams(eps=eps, **PAPER)
        checked = 0
        while checked < 40:
            q, qd = rng.uniform(-2.5, 2.5, 2), rng.normal(scale=0.8, size=2)
            kin = robot.kinematics(q)
            points = np.c_[rng.uniform(-2, 2, (3, 2)), np.zeros(3)]
            if segment_distance(kin.a, kin.b, points).min() < 0.05:
                continue
            checked += 1
            res = danger_field(params, kin.a, kin.b, kin.ja, kin.jb, qd, points)
            np.testing.assert_allclose(res.sdf, closed_form_sdf(eps, kin.a, kin.b, points), rtol=1e-9)
            fd = np.empty_like(res.grad_sdf)
            for i in range(2):
                dq = np.eye(2)[i] * step
                plus, minus = robot.kinematics(q + dq), robot.kinematics(q - dq)
                fd[:, i] = (closed_form_sdf(eps, plus.a, plus.b, points) - closed_form_sdf(eps, minus.a, minus.b, points)) / (2 * step)
            np.testing.assert_allclose(res.grad_sdf, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
            if checked % 8 == 0:
                _, ddf = quad_field(params, kin.a, kin.b, kin.ja, kin.jb, qd, points)
                np.testing.assert_allclose(res.ddf, ddf, rtol=1e-6)


def test_static_closed_form_short_far_and_zero_length_segments():
    """Where the closed form's gradient coefficient cancels (short segments seen from afar, a
    point on the axis) it switches to a series; a zero-length segment is a point source."""
    params = DangerFieldParams(eps=1e-3, **PAPER)
    rng = np.random.default_rng(31)
    a, b = np.array([[0.0, 0.0, 0.0]]), np.array([[0.01, 0.0, 0.0]])
    ja, jb = rng.normal(size=(1, 3, 3)), rng.normal(size=(1, 3, 3))
    qd = rng.normal(size=3)
    points = np.array([[2.0, 0.0, 0.0], [-1.5, 1e-3, 0.0], [0.3, 1.0, -2.0], [0.005, 0.5, 0.0]])
    res = danger_field(params, a, b, ja, jb, qd, points)
    np.testing.assert_allclose(res.sdf, quad_field(params, a, b, ja, jb, qd, points)[0], rtol=1e-12)
    for j, r_j in enumerate(points):
        np.testing.assert_allclose(res.grad_sdf[j], quad_gradients(params, a, b, ja, jb, qd, r_j)[0], rtol=1e-9)
    point = danger_field(params, a, a, ja, jb, qd, points)
    d2 = np.sum(points**2, axis=1)
    np.testing.assert_allclose(point.sdf, 1 / (params.eps + d2), rtol=1e-14)
    expected = (2 * points / (params.eps + d2)[:, None] ** 2) @ ((ja[0] + jb[0]) / 2)
    np.testing.assert_allclose(point.grad_sdf, expected, rtol=1e-9)


@pytest.mark.parametrize("lambdas", EXPONENTS, ids=str)
@pytest.mark.parametrize("eps", [1e-3, 0.1])
def test_kinetic_field_at_sharp_speed_minima(eps, lambdas):
    """|v_s| = sqrt((s - 1/2)^2 + width^2) has a rounded corner at s = 1/2: from wide to sharp."""
    params = DangerFieldParams(eps, *lambdas)
    a, b = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    ja, jb = np.eye(3, 6)[None], np.eye(3, 6, 3)[None]  # qd = (v_a, v_b)
    points = np.array([[0.5, 0.3, 0.1], [1.2, -0.2, 0.0], [0.3, 0.05, 0.0], [-0.4, 0.02, 0.3]])
    for width in (0.3, 0.05, 0.01, 0.004, 0.0015, 9e-4, 2e-4, 1e-5, 1e-7, 0.0):
        qd = np.array([-0.5, width, 0.0, 0.5, width, 0.0])
        res = danger_field(params, a, b, ja, jb, qd, points)
        np.testing.assert_allclose(res.ddf, quad_field(params, a, b, ja, jb, qd, points)[1], rtol=1e-6)
        exact = np.array([quad_gradients(params, a, b, ja, jb, qd, r_j)[1] for r_j in points])
        np.testing.assert_allclose(res.ddf_dqd, exact, rtol=0, atol=1e-6 * np.abs(exact).max())


def test_field_into_matches_danger_field():
    """The low-level entry point fills preallocated outputs with danger_field's results."""
    a, b, ja, jb, qd, points = random_case(np.random.default_rng(41))
    params = DangerFieldParams(eps=0.05, lambda2=2.5)
    outputs = np.full(4, np.nan), np.full(4, np.nan), np.full((4, 4), np.nan), np.full((4, 4), np.nan)
    total = field_into(params, a, b, ja, jb, qd, points, *outputs)
    res = danger_field(params, a, b, ja, jb, qd, points)
    for out, name in zip(outputs, ("sdf", "ddf", "grad_sdf", "ddf_dqd")):
        np.testing.assert_array_equal(out, getattr(res, name))
    assert total == pytest.approx(sum(x.sum() for x in outputs), rel=1e-12)
    # sizes that do not match: NaN, nothing written, no new signature
    for args in ((a, b, ja[:, :, :3].copy(), jb, qd, points), (a, b[:-1].copy(), ja, jb, qd, points),
                 (a, b, ja, jb, qd, points[:3].copy())):
        untouched = [np.zeros_like(x) for x in outputs]
        assert math.isnan(field_into(params, *args, *untouched))
        assert not any(x.any() for x in untouched)
    assert len(_field_kernel.field_one.signatures) == 1


def test_kernels_compile_one_signature_each():
    """Read-only, non-contiguous, float32, int and list inputs, single and batched, all reach
    the kernels as C-contiguous float64 arrays: no new signature (~5 s of compilation each)."""
    a, b, ja, jb, qd, points = random_case(np.random.default_rng(43))
    params = DangerFieldParams(eps=0.1)
    frozen = [x.copy() for x in (a, b, ja, jb, qd, points)]
    for x in frozen:
        x.flags.writeable = False
    strided = [np.asfortranarray(x) for x in (a, b, ja, jb)] + [np.repeat(qd, 2)[::2], points.T.copy().T]
    assert not strided[2].flags.c_contiguous and not strided[4].flags.c_contiguous
    variants = [
        frozen,
        strided,
        [x.astype(np.float32) for x in (a, b, ja, jb, qd, points)],
        [np.round(x).astype(int) for x in (a, b, ja, jb, qd, points)],
        [x.tolist() for x in (a, b, ja, jb, qd, points)],
    ]
    expected = danger_field(params, a, b, ja, jb, qd, points)
    for args in variants:
        res = danger_field(params, *args)
        assert res.sdf.shape == expected.sdf.shape
        batched = [np.stack([x, x]) for x in map(np.asarray, args)]
        for points_arg in (batched[5], args[5]):
            danger_field(params, *batched[:5], points_arg)
    np.testing.assert_array_equal(danger_field(params, *frozen).ddf_dqd, expected.ddf_dqd)
    np.testing.assert_array_equal(danger_field(params, *strided).ddf_dqd, expected.ddf_dqd)
    assert len(_field_kernel.field_one.signatures) == 1
    assert len(_field_kernel.field_batch.signatures) == 1


@pytest.mark.parametrize("lambdas", EXPONENTS, ids=str)
def test_translating_and_nearly_translating_links(lambdas):
    """A link whose ends move (almost) alike: |v_s| is (almost) constant, its kink infinitely
    wide or far off. Found in PPO training: the planar arm at its speed cap, qd = (20, -20),
    moves link 2 in translation up to rounding (|v_b - v_a| ~ 1e-14), which once made the
    sinh map about the slowest point degenerate (ZeroDivisionError)."""
    params = DangerFieldParams(0.1, *lambdas)
    a = np.array([[0.0, 0.0, 0.0], [-0.18309034628930804, -0.983096091486311, 0.0]])
    b = np.array([[-0.18309034628930804, -0.983096091486311, 0.0], [-0.18602494391400556, -1.983091785545431, 0.0]])
    ja = np.zeros((2, 3, 2))
    ja[1, :2, 0] = 0.983096091486311, -0.18309034628930804
    jb = ja.copy()
    jb[0] = ja[1]
    jb[1, :2] = [[1.983091785545431, 0.99999569405912], [-0.18602494391400556, -0.00293459762469753]]
    points = np.array([[0.216, -1.429, 0.0], [0.225, -1.281, 0.0], [0.122, -1.174, 0.0]])
    for qd in (np.array([20.0, -20.0]), np.array([20.0, -20.0 * (1 + 1e-9)]), np.array([3.0, -3.0])):
        res = danger_field(params, a, b, ja, jb, qd, points)
        sdf, ddf = quad_field(params, a, b, ja, jb, qd, points)
        np.testing.assert_allclose(res.sdf, sdf, rtol=1e-6)
        np.testing.assert_allclose(res.ddf, ddf, rtol=1e-6)
        exact = np.array([quad_gradients(params, a, b, ja, jb, qd, r_j)[1] for r_j in points])
        np.testing.assert_allclose(res.ddf_dqd, exact, rtol=0, atol=1e-6 * np.abs(exact).max())
