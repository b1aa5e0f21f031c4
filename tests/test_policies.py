"""dfgym.policies against independent computations of eq 9, eq 17-20 and eq 10-14."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from gymnasium import spaces
from scipy.integrate import quad
from scipy.spatial.transform import Rotation

from dfgym.danger_field import DangerFieldParams, danger_field
from dfgym.envs.contract import EnvContract
from dfgym.models import RobotModel, load_robot
from dfgym.planar_scenarios import DEFAULT_EPS, NOMINAL_PLANAR
from dfgym.policies import (
    POLICY_NAMES,
    FieldGain,
    FirasController,
    PassivityController,
    PDController,
    firas_descent,
    make_policy,
)
from dfgym.robots import robot_spec

PLANAR = load_robot("planar2dof")
IRB = load_robot("irb140")


def fake_env(robot, control_mode, eps=DEFAULT_EPS, m=3, goal_size=2, control_dt=0.004):
    """The contract and spaces a dfgym env exposes on ``unwrapped``."""
    n = robot.nq
    box = lambda *shape: spaces.Box(-np.inf, np.inf, shape, np.float64)  # noqa: E731
    obs = dict(q=box(n), qd=box(n), goal=box(goal_size), points=box(m, 3), points_vel=box(m, 3), sdf=box(m), ddf=box(m))
    if control_mode == "acceleration":
        obs["wrench"] = box(6)
    contract = EnvContract(
        robot=robot_spec(robot.name), robot_model=robot, danger_field_params=DangerFieldParams(eps=eps),
        action_scale=np.full(n, 50.0) if control_mode == "torque" else np.asarray(robot.qd_max) * 5.0,
        control_mode=control_mode, control_dt=control_dt, arm=None, human=None,
    )
    env = SimpleNamespace(contract=contract, observation_space=spaces.Dict(obs),
                          action_space=spaces.Box(-1.0, 1.0, (n,), np.float64))
    env.unwrapped = env
    return env


# -- planar eq 9, from the paper with scipy quadrature ------------------------------------------


def planar_segments(q):
    """Wire model of the planar arm (eq 16 geometry): ends and their velocity maps (2 x 2 each)."""
    c1, s1, c12, s12 = np.cos(q[0]), np.sin(q[0]), np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
    p1, p2 = np.array([c1, s1]), np.array([c1 + c12, s1 + s12])
    j1 = np.array([[-s1, 0.0], [c1, 0.0]])
    j2 = np.array([[-s1 - s12, -s12], [c1 + c12, c12]])
    return [(np.zeros(2), p1, np.zeros((2, 2)), j1), (p1, p2, j1, j2)]


def quad_sdf(eps, q, point):
    total = 0.0
    for a, b, _, _ in planar_segments(q):
        f = lambda s: 1.0 / (eps + np.sum((point - a - s * (b - a)) ** 2))  # noqa: E731 (eq 1)
        total += quad(f, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, limit=200)[0]
    return total


def quad_ddf_dqd(p, q, qd, point):
    """Eq 5 integrated along both links (eq 3), for general lambda."""
    out = np.zeros(2)
    for a, b, ja, jb in planar_segments(q):
        for k in range(2):

            def f(s):
                d = point - a - s * (b - a)
                js = (1 - s) * ja + s * jb
                v = js @ qd
                dist, speed = np.linalg.norm(d), np.linalg.norm(v)
                den = p.eps + dist ** (p.lambda3 + 1)
                g = (p.lambda2 - 1) * speed ** (p.lambda2 - 2) * (v @ js) / speed * (dist * speed + d @ v) / den
                g = g + speed ** (p.lambda2 - 2) * (dist * (v @ js) + speed * (d @ js)) / den
                return g[k]

            out[k] += quad(f, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, limit=200)[0]
    return out


def planar_u(q, goal):
    e = goal - planar_segments(q)[1][1]
    return 0.5 * (e @ e) / (e @ e + 1.0)


def central_difference(f, q, h=1e-5):
    return np.array([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(len(q))])


def random_planar_state(rng, m=3, clearance=0.05):
    q = rng.uniform(-2.5, 2.5, 2)
    qd = rng.normal(scale=0.8, size=2)
    goal = rng.uniform(-1.4, 1.4, 2)
    pts = []
    while len(pts) < m:
        x = rng.uniform(-2.0, 2.0, 2)
        dist = min(np.linalg.norm(x - a - np.clip((x - a) @ (b - a), 0, 1) * (b - a)) for a, b, _, _ in planar_segments(q))
        if dist > clearance:
            pts.append(x)
    return q, qd, goal, np.array(pts)


def planar_eq9_error(eps, seed):
    """Relative error of the planar command against eq 9 by quadrature and finite differences
    (the continuous-time law: no scaling into the torque limits)."""
    rng = np.random.default_rng(seed)
    q, qd, goal, pts = random_planar_state(rng)
    policy = PassivityController.from_env(fake_env(PLANAR, "torque", eps=eps), control_dt=None)
    obs = dict(q=q, qd=qd, goal=goal, points=np.c_[pts, np.zeros(len(pts))])
    p = policy.danger_field_params
    grad_sdf = sum(central_difference(lambda x: quad_sdf(eps, x, r), q) for r in pts)
    ddf_dqd = sum(quad_ddf_dqd(p, q, qd, r) for r in pts)
    minus_grad_u = -central_difference(lambda x: planar_u(x, goal), q)
    steer = (np.eye(2) * (qd @ qd) - np.outer(qd, qd)) @ grad_sdf
    expected = 10.0 * minus_grad_u - 5.0 * steer - 10.0 * qd - 5.0 * ddf_dqd  # section 4 gains, g = 0
    return np.linalg.norm(policy.command(obs) - expected) / np.linalg.norm(expected)


@pytest.mark.parametrize("eps", [0.01, DEFAULT_EPS])
@pytest.mark.parametrize("seed", range(3))
def test_planar_command_is_eq9(eps, seed):
    assert planar_eq9_error(eps, seed) <= 1e-6


# -- eq 20 on the IRB-140 -----------------------------------------------------------------------


def random_irb_state(rng, m=6):
    q = rng.uniform(IRB.q_lower, IRB.q_upper) * 0.8
    qd = rng.normal(scale=0.5, size=6)
    goal_quat = Rotation.random(random_state=rng).as_quat()  # (x, y, z, w)
    goal = np.r_[rng.uniform([0.3, -0.5, 0.1], [0.7, 0.5, 0.6]), goal_quat]
    pts = rng.uniform([-0.5, -1.0, 0.0], [1.2, 1.0, 1.8], (m, 3))
    wrench = rng.normal(scale=[10, 10, 10, 1, 1, 1])
    return dict(q=q, qd=qd, goal=goal, points=pts, wrench=wrench)


def quad_field_3d(eps, q, qd, point):
    """SDF and DDF of eq 1-3 (paper exponents 2, 2, 1) at ``point`` by scipy quadrature along the
    IRB-140 wire model: the segment ends and their velocities from Pinocchio's kinematics."""
    kin = IRB.kinematics(q)
    sdf = ddf = 0.0
    for a, b, ja, jb in zip(kin.a, kin.b, kin.ja, kin.jb):
        va, vb = ja @ qd, jb @ qd

        def d_v(s, a=a, b=b, va=va, vb=vb):
            return point - a - s * (b - a), va + s * (vb - va)

        def static(s):
            d, _ = d_v(s)
            return 1.0 / (eps + d @ d)  # eq 1

        def kinetic(s):
            d, v = d_v(s)
            dist, speed = np.linalg.norm(d), np.linalg.norm(v)
            return speed * (dist * speed + d @ v) / (eps + dist**2)  # eq 2

        sdf += quad(static, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)[0]
        ddf += quad(kinetic, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)[0]
    return sdf, ddf


def pose_u(q, goal, k_p, k_o, zeta):
    """Eq 18 with e = v^d - v(q): position error and quaternion difference (sign-aligned)."""
    kin = IRB.kinematics(q)
    quat = Rotation.from_matrix(kin.ee_rotation).as_quat()
    quat_d = goal[3:] if goal[3:] @ quat >= 0 else -goal[3:]
    e_p, e_q = goal[:3] - kin.ee_position, quat_d - quat
    s = k_p * e_p @ e_p + k_o * e_q @ e_q
    return 0.5 * s / (s + zeta)


@pytest.mark.parametrize("seed", range(4))
def test_acceleration_command_is_eq20(seed):
    rng = np.random.default_rng(seed)
    obs = random_irb_state(rng)
    env = fake_env(IRB, "acceleration", eps=0.1, m=6, goal_size=7)
    policy = PassivityController.from_env(env, control_dt=None)  # the continuous-time law
    q, qd, goal = obs["q"], obs["qd"], obs["goal"]
    gamma, k_p, k_o, zeta, k_d = 200.0, 0.5, 1.0, 0.1, 40.0  # section 6
    kin = IRB.kinematics(q)
    # Eq 19 by hand: quaternions from scipy (scalar last), e_o = eta eps_d - eta_d eps + eps x eps_d.
    quat = Rotation.from_matrix(kin.ee_rotation).as_quat()
    quat_d = goal[3:] if goal[3:] @ quat >= 0 else -goal[3:]
    eps, eta, eps_d, eta_d = quat[:3], quat[3], quat_d[:3], quat_d[3]
    e_p = goal[:3] - kin.ee_position
    e_o = eta * eps_d - eta_d * eps + np.cross(eps, eps_d)
    s = k_p * e_p @ e_p + k_o * (quat_d - quat) @ (quat_d - quat)
    minus_grad_u = zeta * kin.ee_jacobian.T @ np.r_[k_p * e_p, 0.5 * k_o * e_o] / (s + zeta) ** 2
    # alpha = 0.5 SDF, beta = 0.5 DDF (section 6) and the gradients, by scipy quadrature of eq 1-3
    # along the wire model and central differences: not from dfgym.danger_field
    pts, eps_df = obs["points"], 0.1
    sdf = sum(quad_field_3d(eps_df, q, np.zeros(6), r)[0] for r in pts)
    ddf = sum(quad_field_3d(eps_df, q, qd, r)[1] for r in pts)
    grad_sdf = central_difference(lambda x: sum(quad_field_3d(eps_df, x, np.zeros(6), r)[0] for r in pts), q, h=1e-6)
    ddf_dqd = central_difference(lambda x: sum(quad_field_3d(eps_df, q, x, r)[1] for r in pts), qd, h=1e-6)
    alpha, beta = 0.5 * sdf, 0.5 * ddf
    p_perp = np.eye(6) * (qd @ qd) - np.outer(qd, qd)
    expected = (kin.ee_jacobian.T @ obs["wrench"] + gamma * minus_grad_u - k_d * qd
                - alpha * p_perp @ grad_sdf - beta * ddf_dqd)
    got = policy.command(obs)
    # central differences of the quadrature: errors about 5e-8 relative
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())
    # the danger-field terms are far above that tolerance (measured 0.94-1.0 of the command norm)
    field_terms = np.linalg.norm(alpha * p_perp @ grad_sdf) + np.linalg.norm(beta * ddf_dqd)
    assert field_terms > 1e-4 * np.linalg.norm(expected)
    # eq 19 is the gradient of eq 18, and the goal quaternion's sign does not matter.
    fd = -central_difference(lambda x: pose_u(x, goal, k_p, k_o, zeta), q, h=1e-6)
    np.testing.assert_allclose(minus_grad_u, fd, rtol=1e-6, atol=1e-8)
    flipped = dict(obs, goal=np.r_[goal[:3], -goal[3:]])
    np.testing.assert_allclose(policy.command(flipped), got, rtol=1e-12, atol=1e-12)
    # held over the env's 4 ms (from_env): the steering term as the rotation of qd through
    # theta = dt |S| / |qd|, the dissipative terms whole unless they would overshoot
    dt = env.contract.control_dt
    steer, dissipation = -alpha * p_perp @ grad_sdf, -k_d * qd - beta * ddf_dqd
    theta = min(dt * np.linalg.norm(steer) / np.linalg.norm(qd), np.pi / 2)
    rotated = np.cos(theta) * qd + np.sin(theta) * np.linalg.norm(qd) * steer / np.linalg.norm(steer)
    scale = min(1.0, -(qd @ dissipation) / (dt * dissipation @ dissipation))
    held = expected - steer - dissipation + (rotated - qd) / dt + scale * dissipation
    np.testing.assert_allclose(PassivityController.from_env(env).command(obs), held, rtol=1e-6,
                               atol=1e-6 * np.abs(held).max())


# -- structure of eq 9 ------------------------------------------------------------------------


@pytest.mark.parametrize("robot, mode, goal_size", [(PLANAR, "torque", 2), (IRB, "acceleration", 7)])
def test_steering_term_does_no_work(robot, mode, goal_size):
    """qd . (-alpha P(qd) grad SDF^T) = 0 (eq 11-12): the steering term changes no energy."""
    rng = np.random.default_rng(5)
    env = fake_env(robot, mode, m=6, goal_size=goal_size)
    for alpha in (5.0, FieldGain(0.5)):
        steer = PassivityController.from_env(env, alpha=alpha, beta=0.0, control_dt=None)
        plain = PassivityController.from_env(env, alpha=0.0, beta=0.0, control_dt=None)
        held = PassivityController.from_env(env, alpha=alpha, beta=0.0)
        held_plain = PassivityController.from_env(env, alpha=0.0, beta=0.0)
        for _ in range(10):
            obs = random_irb_state(rng) if robot is IRB else dict(
                zip(("q", "qd", "goal", "points"), random_planar_state(rng, m=6)))
            if robot is PLANAR:
                obs["points"] = np.c_[obs["points"], np.zeros(6)]
            qd = obs["qd"]
            diff = steer.command(obs) - plain.command(obs)
            assert np.linalg.norm(diff) > 1e-6
            assert abs(qd @ diff) <= 1e-12 * np.linalg.norm(diff) * np.linalg.norm(qd)
            if mode == "acceleration":  # held over dt: |qd| kept exactly, not lengthened
                dt = env.contract.control_dt
                turned = qd + dt * (held.command(obs) - held_plain.command(obs))
                assert np.linalg.norm(turned) == pytest.approx(np.linalg.norm(qd), rel=1e-12)
                assert np.linalg.norm(qd + dt * diff) > np.linalg.norm(qd)  # what one explicit step does


def test_storage_decreases_along_planar_closed_loop():
    """Theorem 3.3 / eq 12 and 14: dV/dt = -qd^T K_D qd - beta lambda2 DDF <= 0.

    Eq 8 (T_ext = 0) under eq 9 evaluated continuously, by RK4 at 1 ms, with the dissipation
    integrated alongside as a fifth state W. RK4's local error is O(h^5), about 1e-13 here:
    V must never increase by more than 1e-10 per step, and V(0) - V(t) must equal W(t) to 1e-6
    (measured 2.4e-7: the quadrature nodes of the danger field move with the state, so the
    right-hand side is only piecewise smooth).
    """
    scenario = NOMINAL_PLANAR
    policy = PassivityController.from_env(fake_env(PLANAR, "torque"), control_dt=None)  # eq 9 as it is
    goal, points, params = np.array(scenario.goal), scenario.points, policy.danger_field_params

    def f(x):
        q, qd = x[:2], x[2:4]
        tau = policy.command(dict(q=q, qd=qd, goal=goal, points=points))
        qdd = np.linalg.solve(PLANAR.mass_matrix(q), tau - PLANAR.coriolis(q, qd) @ qd)
        kin = PLANAR.kinematics(q)
        ddf = danger_field(params, kin.a, kin.b, kin.ja, kin.jb, qd, points).ddf.sum()
        return np.r_[qd, qdd, qd @ (10.0 * qd) + 5.0 * 2.0 * ddf]  # K_D = 10 I, beta = 5, lambda2 = 2

    def storage(x):
        return policy.storage(dict(q=x[:2], qd=x[2:4], goal=goal, points=points))

    x = np.r_[scenario.start_q, 0.6, -0.9, 0.0]  # moving, so the DDF terms act
    dt = 1e-3
    v0 = v = storage(x)
    increases = []
    for _ in range(1500):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        v_new = storage(x)
        increases.append(v_new - v)
        v = v_new
    assert max(increases) <= 1e-10
    assert v < 0.9 * v0
    assert v0 - v == pytest.approx(x[4], rel=1e-6)


# -- FIRAS and PD -----------------------------------------------------------------------------


def firas_repulsion_by_quadrature(eps, q, pts, threshold=5.0):
    """U_rep of eq 17, sum_j max(SDF_j - SDF_t, 0)^2, with SDF_j by scipy quadrature of eq 1."""
    excess = [max(quad_sdf(eps, q, r[:2]) - threshold, 0.0) for r in pts]
    return float(np.dot(excess, excess))


def test_firas_command_is_eq17_by_quadrature():
    """-gamma grad U - grad U_rep - K_D qd with U_rep from scipy's SDF and central differences:
    nothing of dfgym's danger field or of FIRAS's own repulsion() in the expected value."""
    rng = np.random.default_rng(7)
    policy = FirasController.from_env(fake_env(PLANAR, "torque"))
    pd = PDController.from_env(fake_env(PLANAR, "torque"))
    eps, gamma, k_d = DEFAULT_EPS, 10.0, 10.0  # section 4
    active = 0
    for _ in range(10):
        q, _, goal, _ = random_planar_state(rng)
        a, b, _, _ = planar_segments(q)[rng.integers(2)]
        normal = np.array([a[1] - b[1], b[0] - a[0]])  # unit: the links are 1 m long
        on_link = a + rng.uniform(0.2, 0.8) * (b - a)
        pts = np.c_[on_link + np.outer(rng.uniform(0.1, 0.3, 3) * rng.choice([-1, 1], 3), normal), np.zeros(3)]
        qd = rng.normal(size=2)
        obs = dict(q=q, qd=qd, goal=goal, points=pts)
        grad_rep = central_difference(lambda x: firas_repulsion_by_quadrature(eps, x, pts), q, h=1e-6)
        grad_u = central_difference(lambda x: planar_u(x, goal), q, h=1e-6)
        expected = -gamma * grad_u - grad_rep - k_d * qd
        np.testing.assert_allclose(policy.command(obs), expected, rtol=1e-6, atol=1e-5)
        # its storage adds U_rep to gamma U + 1/2 qd^T B qd
        v = gamma * planar_u(q, goal) + 0.5 * qd @ PLANAR.mass_matrix(q) @ qd + firas_repulsion_by_quadrature(eps, q, pts)
        assert policy.storage(obs) == pytest.approx(v, rel=1e-9)
        on = max(quad_sdf(eps, q, r[:2]) for r in pts) > 5.0
        active += on
        if not on:
            np.testing.assert_allclose(policy.command(obs), pd.command(obs), rtol=1e-12)
    assert active >= 2  # the repulsion was tested, not only the attraction


def test_firas_gain_and_threshold_from_an_influence_distance():
    """eta scales U_rep and its gradient; SDF_t from rho_0 is the median SDF at points rho_0 from
    the wire model at home, recomputed here with scipy's quadrature of eq 1 on the planar arm;
    it falls with rho_0; the planar default stays section 4's SDF_t = 5, eta = 1."""
    from dfgym.policies.firas import influence_threshold
    from dfgym.robots import ROBOTS

    env = fake_env(PLANAR, "torque")
    default = FirasController.from_env(env)
    assert (default.sdf_threshold, default.repulsion_gain, default.influence_distance) == (5.0, 1.0, None)
    rng = np.random.default_rng(3)
    q, qd, goal, _ = random_planar_state(rng)
    a, b, _, _ = planar_segments(q)[0]
    pts = np.c_[np.array([(a + b) / 2 + 0.15 * np.array([a[1] - b[1], b[0] - a[0]])] * 3), np.zeros(3)]
    obs = dict(q=q, qd=qd, goal=goal, points=pts)
    stronger = FirasController.from_env(env, repulsion_gain=3.0)
    attraction = PDController.from_env(env)
    np.testing.assert_allclose(stronger.command(obs) - attraction.command(obs),
                               3.0 * (default.command(obs) - attraction.command(obs)), rtol=1e-12)
    # SDF_t from rho_0, by quadrature at the planar home (ROBOTS' spec) over the same points
    home = np.array(ROBOTS["planar2dof"].home)
    rho = 0.3
    segments = planar_segments(home)
    values = []
    for a, b, _, _ in segments:
        axis = np.r_[b - a, 0.0]
        normal = np.array([-axis[1], axis[0], 0.0]) / np.linalg.norm(axis)
        for s in np.linspace(0.0, 1.0, 5):
            for angle in np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False):
                # the planar wire model lies in z = 0: the normal circle spans the in-plane normal and z
                p = np.r_[a + s * (b - a), 0.0] + rho * (np.cos(angle) * normal + np.sin(angle) * np.array([0.0, 0.0, 1.0]))
                if min(_point_segment(p, np.r_[u, 0.0], np.r_[v, 0.0]) for u, v, _, _ in segments) >= rho - 1e-9:
                    values.append(sum(quad(lambda t: 1.0 / (DEFAULT_EPS + np.sum((p - np.r_[u + t * (v - u), 0.0]) ** 2)),
                                           0.0, 1.0, epsabs=0.0, epsrel=1e-12)[0] for u, v, _, _ in segments))  # eq 1, 3
    threshold = FirasController.from_env(env, influence_distance=rho).sdf_threshold
    assert threshold == pytest.approx(float(np.median(values)), rel=1e-6)
    model = PLANAR
    params = DangerFieldParams(eps=DEFAULT_EPS)
    values_at = [influence_threshold(model.name, model.urdf_path, model.ee_frame, params, r, (tuple(home),))
                 for r in (0.1, 0.3, 0.6)]
    assert values_at[0] > values_at[1] > values_at[2]
    with pytest.raises(ValueError, match="not both"):
        FirasController.from_env(env, sdf_threshold=5.0, influence_distance=0.3)
    with pytest.raises(ValueError, match="influence_distance"):
        FirasController.from_env(env, influence_distance=-0.3)
    with pytest.raises(ValueError, match="repulsion_gain"):
        FirasController.from_env(env, repulsion_gain=0.0)
    with pytest.raises(ValueError, match=r"repulsion_gain = 2000.0: above 1000.0, .* robot 'planar2dof' allows"):
        FirasController.from_env(env, repulsion_gain=2000.0)  # the planar spec's max_gains


def test_held_damping_outside_the_stable_range_is_refused():
    """Torque arms: K_D held over control_dt must keep dt max eig(B^-1 K_D) < 2 (else one step of
    B qdd = -K_D qd overshoots: |1 - dt lambda| > 1). The Panda's former gains (4.2 at 1 ms, the
    flailing of docs/measurements.md) and a stiff planar K_D are refused, naming k_d; the same
    planar K_D passes where the explicit step, recomputed here, is a contraction."""
    import gymnasium as gym

    import dfgym  # noqa: F401

    panda = gym.make("dfgym/FrankaReach-v1")
    with pytest.raises(ValueError, match=r"k_d: .* reaches 4\.2"):
        PDController.from_env(panda, k_d=(20.0, 20.0, 20.0, 20.0, 2.0, 2.0, 0.5))
    PDController.from_env(panda)  # the shipped gains pass
    panda.close()
    env = fake_env(PLANAR, "torque")
    with pytest.raises(ValueError, match="k_d"):
        PDController.from_env(env, k_d=400.0)
    rng = np.random.default_rng(0)
    worst = max(np.abs(np.linalg.eigvals(np.eye(2) - 0.004 * np.linalg.solve(PLANAR.mass_matrix(q), 20.0 * np.eye(2)))).max()
                for q in rng.uniform(PLANAR.q_lower, PLANAR.q_upper, (200, 2)))
    assert worst < 1.0
    PDController.from_env(env, k_d=20.0)
    PDController(PLANAR, DangerFieldParams(eps=DEFAULT_EPS), env.unwrapped.contract.action_scale, "torque",
                 k_d=400.0, control_dt=None)  # the continuous-time law: nothing is held


def test_passivity_refuses_an_eps_below_its_measured_stable_range():
    """The smallest eps measured stable per robot (docs/measurements.md): the Panda's held-torque law
    at eps 1 pressed the table with 1.5 kN and broke (13) by 9-11 J, so eps < 2 is refused there;
    the IRB-140 below 0.1. The bound itself and the other controllers pass."""
    panda = load_robot("franka_panda")
    with pytest.raises(ValueError, match=r"eps = 1\.0: below 2\.0"):
        PassivityController.from_env(fake_env(panda, "torque", eps=1.0, goal_size=7, control_dt=0.001))
    PassivityController.from_env(fake_env(panda, "torque", eps=2.0, goal_size=7, control_dt=0.001))
    FirasController.from_env(fake_env(panda, "torque", eps=1.0, goal_size=7, control_dt=0.001))
    with pytest.raises(ValueError, match="eps"):
        PassivityController.from_env(fake_env(IRB, "acceleration", eps=0.05, goal_size=7))
    PassivityController.from_env(fake_env(IRB, "acceleration", eps=0.1, goal_size=7))


def test_gains_above_their_measured_stable_range_are_refused():
    """Each robot spec's max_gains (docs/measurements.md): above them the loop was measured to
    break (13) or run into kN contacts (Panda: constant alpha 5 hit the environment at 2.6 kN;
    IRB-140: alpha = FieldGain(5) broke (13) by 26 J). Constants and FieldGain factors have
    their own limits; the limits themselves pass."""
    panda = fake_env(load_robot("franka_panda"), "torque", eps=2.0, goal_size=7, control_dt=0.001)
    irb = fake_env(IRB, "acceleration", eps=0.5, goal_size=7)
    with pytest.raises(ValueError, match=r"alpha = 5\.0: above 0\.5, .* robot 'franka_panda'"):
        PassivityController.from_env(panda, alpha=5.0)
    with pytest.raises(ValueError, match=r"alpha = FieldGain\(0\.1\): above 0\.05"):
        PassivityController.from_env(panda, alpha=FieldGain(0.1))
    with pytest.raises(ValueError, match=r"alpha = FieldGain\(5\.0\): above 2\.0, .* robot 'irb140'"):
        PassivityController.from_env(irb, alpha=FieldGain(5.0))
    with pytest.raises(ValueError, match=r"beta = 600\.0: above 500\.0"):
        PassivityController.from_env(irb, beta=600.0)
    with pytest.raises(ValueError, match=r"repulsion_gain = 500\.0: above 400\.0"):
        FirasController.from_env(irb, repulsion_gain=500.0)
    PassivityController.from_env(panda, alpha=0.5, beta=FieldGain(5.0))
    PassivityController.from_env(irb, alpha=50.0, beta=FieldGain(50.0))
    FirasController.from_env(irb, repulsion_gain=400.0)
    # studying the loop beyond them is an explicit choice; a robot whose spec gives none has none
    assert PassivityController.from_env(panda, alpha=5.0, allow_unstable=True).alpha == 5.0
    assert FirasController.from_env(irb, repulsion_gain=500.0, allow_unstable=True).repulsion_gain == 500.0
    with pytest.raises(ValueError, match="allow_unstable must be true or false"):
        PassivityController.from_env(panda, allow_unstable="yes")
    toy = RobotModel("toy_arm", PLANAR.urdf_path, PLANAR.ee_frame)  # no spec of that name: no limits
    gains = dict(gamma=10.0, k_d=10.0, k_p=1.0, k_o=1.0, zeta=1.0, alpha=1e4, beta=1e4)
    assert PassivityController(toy, DangerFieldParams(eps=0.1), np.full(2, 50.0), "torque", **gains).alpha == 1e4


def _point_segment(p, a, b) -> float:
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - a - t * (b - a)))


def test_pd_is_attractive_law_with_damping():
    rng = np.random.default_rng(8)
    policy = PDController.from_env(fake_env(PLANAR, "torque"), gamma=3.0, k_d=[2.0, 4.0])
    q, qd, goal, _ = random_planar_state(rng)
    expected = -3.0 * central_difference(lambda x: planar_u(x, goal), q) - np.array([2.0, 4.0]) * qd
    np.testing.assert_allclose(policy.command(dict(q=q, qd=qd, goal=goal)), expected, rtol=1e-7)


def test_firas_descent_is_trapped_on_nominal_scenario():
    """Section 4 / Fig. 3: steepest descent on eq 17 stops at a stationary point short of the goal."""
    s = NOMINAL_PLANAR
    result = firas_descent(PLANAR, s.goal, s.points, s.start_q, DangerFieldParams(eps=DEFAULT_EPS))
    assert result.error > 0.1
    assert result.gradient_norm < 1e-3
    np.testing.assert_array_equal(result.path[0], s.start_q)


# -- interface --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", POLICY_NAMES)
@pytest.mark.parametrize("robot, mode, goal_size", [(PLANAR, "torque", 2), (IRB, "acceleration", 7)])
def test_batched_predict_equals_loop(name, robot, mode, goal_size):
    rng = np.random.default_rng(9)
    env = fake_env(robot, mode, m=6, goal_size=goal_size)
    policy = make_policy(name, env)
    env.observation_space.seed(9)  # its unbounded boxes sample the keys not set below
    singles = []
    for _ in range(4):
        obs = env.observation_space.sample()
        obs["q"] = rng.uniform(robot.q_lower, robot.q_upper) * 0.8
        obs["qd"] = rng.normal(size=robot.nq)
        obs["points"] = rng.uniform(-1.5, 1.5, (6, 3))
        obs["goal"] = rng.uniform(-0.5, 0.5, goal_size) + (1.0 if goal_size == 2 else 0.0)
        if goal_size == 7:
            obs["goal"][3:] = Rotation.random(random_state=rng).as_quat()
        singles.append(obs)
    batch = {k: np.stack([o[k] for o in singles]) for k in singles[0]}
    actions, state = policy.predict(batch, state="s", episode_start=np.ones(4, bool))
    assert state == "s" and actions.shape == (4, robot.nq)
    expected = np.stack([policy.predict(o)[0] for o in singles])
    np.testing.assert_array_equal(actions, expected)
    assert np.all(np.abs(actions) <= 1.0)
    np.testing.assert_allclose(policy.command(batch), np.stack([policy.command(o) for o in singles]))
    np.testing.assert_allclose(policy.storage(batch), [policy.storage(o) for o in singles])
    np.testing.assert_array_equal(actions, np.clip(policy.command(batch) / env.contract.action_scale, -1, 1))


def test_defaults_are_the_papers():
    planar = PassivityController.from_env(fake_env(PLANAR, "torque"))
    assert (planar.gamma, planar.alpha, planar.beta, planar.zeta, planar.k_p) == (10.0, 5.0, 5.0, 1.0, 1.0)
    np.testing.assert_array_equal(planar.k_d, 10.0 * np.eye(2))
    irb = PassivityController.from_env(fake_env(IRB, "acceleration", goal_size=7))
    assert (irb.gamma, irb.k_p, irb.k_o, irb.zeta) == (200.0, 0.5, 1.0, 0.1)
    assert irb.alpha == FieldGain(0.5) and irb.beta == FieldGain(0.5)
    np.testing.assert_array_equal(irb.k_d, 40.0 * np.eye(6))


def test_unknown_policy_name_lists_known():
    with pytest.raises(ValueError, match="passivity.*firas.*pd"):
        make_policy("sac", fake_env(PLANAR, "torque"))


@pytest.mark.parametrize(
    "cls, param, value",
    [
        (PassivityController, "gamma", -1.0),
        (PassivityController, "k_d", -10.0),
        (PassivityController, "k_d", [[1.0, 2.0], [2.0, 1.0]]),
        (PassivityController, "alpha", -5.0),
        (PassivityController, "beta", -5.0),
        (PassivityController, "zeta", 0.0),
        (PassivityController, "k_p", -0.5),
        (PassivityController, "k_o", np.nan),
        (FirasController, "sdf_threshold", -5.0),
        (PDController, "gamma", "big"),
        (PDController, "k_d", "big"),
        (PDController, "k_d", [1.0, 2.0, 3.0]),
        (PassivityController, "alpha", "field"),
    ],
)
def test_bad_gains_raise_naming_the_argument(cls, param, value):
    with pytest.raises(ValueError, match=param):
        cls.from_env(fake_env(PLANAR, "torque"), **{param: value})
    for bad in (-0.5, "half"):
        with pytest.raises(ValueError, match="factor"):
            FieldGain(bad)


@pytest.mark.parametrize(
    "change, key",
    [
        (dict(q=np.zeros(3)), "q"),
        (dict(qd=np.zeros((2, 1))), "qd"),
        (dict(goal=np.zeros(4)), "goal"),
        (dict(points=np.zeros((3, 2))), "points"),
        (dict(q=np.array([0.0, np.nan])), "q"),
        (dict(goal=None), "goal"),
    ],
)
def test_bad_observations_raise_naming_the_key(change, key):
    policy = PassivityController.from_env(fake_env(PLANAR, "torque"))
    obs = dict(q=np.zeros(2), qd=np.zeros(2), goal=np.array([1.0, 1.0]), points=np.ones((3, 3)))
    with pytest.raises(ValueError, match=key):
        policy.command({**obs, **change})
    with pytest.raises(ValueError, match="points"):
        policy.command({k: v for k, v in obs.items() if k != "points"})
    with pytest.raises(ValueError, match="obs"):
        policy.command(np.zeros(2))


def test_non_unit_goal_quaternion_raises():
    policy = PassivityController.from_env(fake_env(IRB, "acceleration", goal_size=7))
    obs = random_irb_state(np.random.default_rng(0))
    obs["goal"][3:] *= 2.0
    with pytest.raises(ValueError, match="quaternion"):
        policy.command(obs)


# -- held over a control period (acceleration arms) -------------------------------------------


def test_held_steering_keeps_the_speed():
    """The steering term as applied turns qd without lengthening it (one explicit step of S
    adds dt^2 |S|^2 to |qd|^2), up to a quarter turn; small turns are the plain term."""
    from dfgym.policies.passivity import _add_held

    rng = np.random.default_rng(3)
    dt, n = 0.004, 6
    for _ in range(100):
        qd, grad = rng.normal(size=n), rng.normal(size=n)
        steer = -10.0 ** rng.uniform(-1, 5) * ((qd @ qd) * grad - (qd @ grad) * qd)  # -alpha P(qd) grad
        out = np.zeros(n)
        _add_held(qd, steer, np.zeros(n), dt, out)
        after = qd + dt * out
        assert np.linalg.norm(after) == pytest.approx(np.linalg.norm(qd), rel=1e-12)
        turn = math.acos(np.clip(after @ qd / (qd @ qd), -1, 1))
        assert turn == pytest.approx(min(dt * np.linalg.norm(steer) / np.linalg.norm(qd), math.pi / 2), rel=1e-6)
        assert np.linalg.norm(qd + dt * steer) > np.linalg.norm(qd)
        gentle = steer * 1e-4 * np.linalg.norm(qd) / (dt * np.linalg.norm(steer))  # a turn of 1e-4 rad
        small = np.zeros(n)
        _add_held(qd, gentle, np.zeros(n), dt, small)
        np.testing.assert_allclose(small, gentle, rtol=0, atol=1e-4 * np.linalg.norm(gentle))


def test_held_dissipation_cannot_overshoot():
    """-K_D qd - beta dDF/dqd^T held over dt: whole where one step cannot take |qd| past its
    minimum along it, else scaled onto that minimum; never lengthening qd."""
    from dfgym.policies.passivity import _add_held

    rng = np.random.default_rng(4)
    dt, n = 0.004, 6
    capped = 0
    for _ in range(100):
        qd = rng.normal(size=n)
        a = rng.normal(size=(n, n))
        dissipation = -(a @ a.T + np.eye(n)) @ qd * 10.0 ** rng.uniform(0, 4)
        out = np.zeros(n)
        _add_held(qd, np.zeros(n), dissipation, dt, out)
        t_min = -(qd @ dissipation) / (dt * dissipation @ dissipation)  # |qd + t dt D| is least at t_min
        np.testing.assert_allclose(out, min(1.0, t_min) * dissipation, rtol=1e-12)
        assert np.linalg.norm(qd + dt * out) <= np.linalg.norm(qd)
        capped += t_min < 1.0
    assert 10 < capped < 90  # both cases
