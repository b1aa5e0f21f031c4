"""The danger field of a robot's wire model (paper eq 1-7), in pure NumPy.

The elementary fields of a robot point ``r_s`` moving at ``v_s``, seen from a point ``r_j``
(``d = r_j - r_s``), are

    SDF_e = 1 / (eps + |d|^lambda1)                                          (eq 1)
    DDF_e = |v_s|^(lambda2 - 1) (|d| |v_s| + d . v_s) / (eps + |d|^(lambda3 + 1))  (eq 2)

and the cumulative field of a link is their integral over its wire-model segment
``r_s(s) = a + s (b - a)``, ``s in [0, 1]`` (eq 3), summed over links. :func:`danger_field`
returns, at every point, SDF, DDF, the gradient dSDF/dq and the velocity gradient dDDF/dqd
(eq 5), with dDDF/dqd = 0 where v_s = 0 (note 3).

Quadrature
----------
Gauss-Legendre after sinh changes of variable, ``s = c + w sinh(t)``, that cancel the
integrands' near-singular spots. The segment is cut at the projection ``s0`` of the point on
the segment's line (the peak of 1 / (eps + |d|^2) and the kink of |d|; map width
``w = sqrt(h^2 + eps^(2 / lambda1)) / l``, ``h`` the point's distance from the line, ``l`` the
segment length: for lambda1 = lambda3 + 1 = 2 this turns 1 / (eps + |d|^2) ds into
dt / (l rho cosh t), analytic in a strip of half-width pi/2 whatever rho) and at the slowest
point ``sv`` of the segment (the kink of |v_s|, of width min |v_s| / |v_b - v_a|), where that
kink is sharp; between the two cuts the range is shared in proportion to the two widths. Each
of the four pieces gets ``NODES`` nodes, and all integrands use the same nodes, so Theorem 3.1
(eq 7), ``ddf_dqd @ qd == lambda2 * ddf``, holds to rounding error whatever the quadrature error.

Measured error (``tests/test_danger_field.py``; scipy's adaptive quadrature, the arctan closed
form of the static field for lambda1 = 2, central differences): for points at least 2 cm from
every segment, eps in [1e-3, 1], segments of 1 cm to 2 m, random 3-D chains and planar-arm
configurations, the largest relative errors seen were 2e-11 (SDF), 2e-7 (DDF) and 1e-6
(dSDF/dq, at the finite differences' own accuracy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NODES = 10
"""Gauss-Legendre nodes per sub-interval (four sub-intervals per link and point)."""

_GL_X, _GL_W = np.polynomial.legendre.leggauss(NODES)
_TINY = 1e-300  # floor of squared lengths and speeds before division
_MIN_WIDTH = 0.02  # kinks of |v_s| (min |v_s| / |w|, in segments) narrower than this are corners
_KINK_WIDTH = 0.5  # and wider ones than this are smooth
_CHUNK = 256  # configurations per pass of the batched core


@dataclass(frozen=True)
class DangerFieldParams:
    """Parameters of eq 1-2: ``eps > 0``, ``lambda1 >= 2``, ``lambda2 >= 2``, ``lambda3 >= 1``."""

    eps: float
    lambda1: float = 2.0
    lambda2: float = 2.0
    lambda3: float = 1.0

    def __post_init__(self) -> None:
        for name, low, strict in (
            ("eps", 0.0, True),
            ("lambda1", 2.0, False),
            ("lambda2", 2.0, False),
            ("lambda3", 1.0, False),
        ):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be a real number, got {value!r}") from None
            if not np.isfinite(value) or value < low or (strict and value == low):
                bound = f"> {low:g}" if strict else f">= {low:g}"
                raise ValueError(f"{name} must be finite and {bound}, got {value!r}")
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class DangerFieldResult:
    """Cumulative danger field at m points (eq 3), with a leading batch axis if the input had one.

    ``sdf``, ``ddf``: (m,) static and kinetic field; ``grad_sdf``: (m, n) dSDF_j/dq;
    ``ddf_dqd``: (m, n) dDDF_j/dqd (eq 5), which is also dDF_j/dqd.
    """

    sdf: np.ndarray
    ddf: np.ndarray
    grad_sdf: np.ndarray
    ddf_dqd: np.ndarray

    @property
    def df(self) -> np.ndarray:
        """Total field DF = SDF + DDF at each point."""
        return self.sdf + self.ddf


def danger_field(
    params: DangerFieldParams,
    a: np.ndarray,
    b: np.ndarray,
    ja: np.ndarray,
    jb: np.ndarray,
    qd: np.ndarray,
    points: np.ndarray,
) -> DangerFieldResult:
    """Danger field of L wire-model segments at m points (eq 1-3) and its gradients (eq 5).

    ``a``, ``b``: (L, 3) segment ends; ``ja``, ``jb``: (L, 3, n) positional Jacobians of the
    ends; ``qd``: (n,) joint velocities; ``points``: (m, 3). A leading batch axis B on ``a``,
    ``b``, ``ja``, ``jb``, ``qd`` (and optionally on ``points``, as (B, m, 3)) evaluates B
    configurations at once and gives results with a leading B.

    Raises ValueError naming the argument for a bad shape or a NaN/inf entry.
    """
    if not isinstance(params, DangerFieldParams):
        raise ValueError(f"params must be a DangerFieldParams, got {type(params).__name__}")
    arrays = [_as_float_array(name, value) for name, value in zip(_ARGS, (a, b, ja, jb, qd, points))]
    batched = _check_shapes(*arrays)
    if not batched:
        arrays = [x[None] for x in arrays]
    elif arrays[5].ndim == 2:
        arrays[5] = arrays[5][None]
    with np.errstate(invalid="ignore", over="ignore"):  # bad input is reported below instead
        if len(arrays[0]) <= _CHUNK:
            sdf, ddf, grad_sdf, ddf_dqd = _field(params, *arrays)
        else:  # chunks keep the node arrays in cache
            chunks = [
                _field(params, *(x if x.shape[0] == 1 else x[i : i + _CHUNK] for x in arrays))
                for i in range(0, len(arrays[0]), _CHUNK)
            ]
            sdf, ddf, grad_sdf, ddf_dqd = (np.concatenate(parts) for parts in zip(*chunks))
    # Non-finite input always reaches the output, so one check here covers all of it.
    if not np.isfinite(sdf.sum() + ddf.sum() + grad_sdf.sum() + ddf_dqd.sum()):
        for name, x in zip(_ARGS, arrays):
            if not np.isfinite(x).all():
                raise ValueError(f"{name} must be finite (it contains NaN or inf)")
        raise ValueError("danger field overflowed: inputs are finite but too large")
    if not batched:
        sdf, ddf, grad_sdf, ddf_dqd = sdf[0], ddf[0], grad_sdf[0], ddf_dqd[0]
    return DangerFieldResult(sdf, ddf, grad_sdf, ddf_dqd)


_ARGS = ("a", "b", "ja", "jb", "qd", "points")


def _as_float_array(name: str, value) -> np.ndarray:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers") from None


def _check_shapes(a, b, ja, jb, qd, points) -> bool:
    """Raise ValueError naming the first argument of a wrong shape; return whether batched."""
    batched = a.ndim == 3
    lead = a.shape[:1] if batched else ()
    if a.ndim not in (2, 3) or a.shape[-1] != 3 or a.shape[-2] == 0:
        raise ValueError(f"a must have shape (L, 3) or (B, L, 3) with L >= 1, got {a.shape}")
    if b.shape != a.shape:
        raise ValueError(f"b must have the shape of a, {a.shape}, got {b.shape}")
    if ja.shape[:-1] != a.shape or ja.ndim != a.ndim + 1 or ja.shape[-1] == 0:
        raise ValueError(f"ja must have shape {(*a.shape, 'n')} with n >= 1, got {ja.shape}")
    if jb.shape != ja.shape:
        raise ValueError(f"jb must have the shape of ja, {ja.shape}, got {jb.shape}")
    if qd.shape != (*lead, ja.shape[-1]):
        raise ValueError(f"qd must have shape {(*lead, ja.shape[-1])}, got {qd.shape}")
    if not (points.ndim == 2 or (batched and points.shape[:1] == lead and points.ndim == 3)) or points.shape[-1] != 3:
        allowed = f"(m, 3) or {(*lead, 'm', 3)}" if batched else "(m, 3)"
        raise ValueError(f"points must have shape {allowed}, got {points.shape}")
    return batched


def _field(p: DangerFieldParams, a, b, ja, jb, qd, points):
    """Batched core: a, b (B, L, 3); ja, jb (B, L, 3, n); qd (B, n); points (B or 1, m, 3)."""
    n_batch, n_links, _, n_joints = ja.shape
    n_points = points.shape[1]
    jab = np.concatenate([ja, jb], axis=2).reshape(n_batch, n_links * 6, n_joints)
    vab = (jab @ qd[:, :, None]).reshape(n_batch, n_links, 2, 3)
    basis = np.empty((n_batch, n_links, 3, 3))                   # rows u, va, w:
    u, va, w = basis[:, :, 0], basis[:, :, 1], basis[:, :, 2]    # r_s = a + s u, v_s = va + s w
    np.subtract(b, a, out=u)
    va[...] = vab[:, :, 0]
    np.subtract(vab[:, :, 1], va, out=w)
    gram = basis @ basis.swapaxes(-1, -2)
    l2 = np.maximum(gram[..., 0, 0, None], _TINY)                # (B, L, 1)
    uva, uw = gram[..., 0, 1, None], gram[..., 0, 2, None]
    va2, vaw, w2 = gram[..., 1, 1, None], gram[..., 1, 2, None], gram[..., 2, 2, None]
    d0 = points[:, None, :, :] - a[:, :, None, :]                # r_j - a (B, L, m, 3)
    proj = d0 @ basis.swapaxes(-1, -2)                           # d0.u, d0.va, d0.w (B, L, m, 3)
    d0u, d0va, d0w = proj[..., 0], proj[..., 1], proj[..., 2]

    # Each sub-interval gets a sinh map about its kink: the point's projection s0 (peak of
    # 1 / (eps + |d|^2), kink of |d|) or the segment's slowest point sv (kink of |v_s|).
    s0 = d0u / l2
    h2 = np.maximum((d0 * d0).sum(axis=-1) - s0 * d0u, 0.0)      # squared distance from the line
    width_d = np.sqrt((h2 + p.eps ** (2.0 / p.lambda1)) / l2)
    w2_safe = np.maximum(w2, _TINY)
    sv = -vaw / w2_safe
    width_v = np.sqrt(np.maximum(va2 * w2 - vaw * vaw, 0.0)) / w2_safe   # min |v_s| / |w|
    s0c = np.minimum(np.maximum(s0, 0.0), 1.0)
    # The kink of |v_s| at sv: narrower than _MIN_WIDTH it is a corner, and the break point at sv
    # suffices; wider than _KINK_WIDTH |v_s| is smooth and sv is no break point; in between it
    # gets a sinh map of its own. Elsewhere the map about s0 serves.
    own_map = (width_v >= _MIN_WIDTH) & (width_v < _KINK_WIDTH)
    svc = np.where(width_v < _KINK_WIDTH, np.minimum(np.maximum(sv, 0.0), 1.0), s0c)
    sv, width_v = np.where(own_map, sv, s0), np.where(own_map, width_v, width_d)
    d_first = s0c <= svc
    # Sub-intervals [0, x1], [x1, split], [split, x2], [x2, 1] with {x1, x2} = {s0c, svc}; the
    # split between the two maps is shared in proportion to their widths.
    split = s0c + (svc - s0c) * (width_d / (width_d + width_v))
    ends = np.empty((2, n_batch, n_links, n_points, 4))
    lo, hi = ends
    lo[..., 0] = 0.0
    np.minimum(s0c, svc, out=lo[..., 1])
    np.maximum(s0c, svc, out=hi[..., 2])
    lo[..., 2] = split
    hi[..., 0], hi[..., 1], lo[..., 3], hi[..., 3] = lo[..., 1], split, hi[..., 2], 1.0
    maps = np.empty((2, n_batch, n_links, n_points, 4))          # centre and width of each map
    centre, width = maps
    centre[..., :2] = np.where(d_first, s0, sv)[..., None]
    centre[..., 2:] = np.where(d_first, sv, s0)[..., None]
    width[..., :2] = np.where(d_first, width_d, width_v)[..., None]
    width[..., 2:] = np.where(d_first, width_v, width_d)[..., None]
    t_lo, t_hi = np.arcsinh((ends - centre) / width)
    half = (0.5 * (t_hi - t_lo))[..., None]
    t = (0.5 * (t_hi + t_lo))[..., None] + half * _GL_X           # (B, L, m, 4, K)
    shape = (n_batch, n_links, n_points, 4 * NODES)
    s = (centre[..., None] + width[..., None] * np.sinh(t)).reshape(shape)   # nodes (B, L, m, N)
    weights = np.empty((*shape, 3))                              # weight * (1, s, s^2)
    np.multiply((half * width[..., None]) * _GL_W, np.cosh(t), out=weights[..., 0].reshape(t.shape))
    np.multiply(weights[..., 0], s, out=weights[..., 1])
    np.multiply(weights[..., 1], s, out=weights[..., 2])

    # The integrands at the nodes, from polynomials in s.
    e = s - s0[..., None]
    dist2 = h2[..., None] + l2[..., None] * (e * e)              # |d(s)|^2
    dist = np.sqrt(dist2)
    dv = d0va[..., None] + s * ((d0w - uva)[..., None] - s * uw[..., None])   # d(s) . v_s(s)
    speed2 = np.maximum(va2[..., None] + s * (2.0 * vaw[..., None] + s * w2[..., None]), 0.0)
    speed = np.sqrt(speed2)
    g = np.empty((n_batch, n_links, n_points, 5, 4 * NODES))     # sdf_e, ddf_e, f, alpha, beta
    inv1 = g[..., 0, :]
    np.divide(1.0, p.eps + dist2 ** (0.5 * p.lambda1), out=inv1)              # eq 1
    if p.lambda3 + 1.0 == p.lambda1:
        inv3 = inv1
    else:
        inv3 = 1.0 / (p.eps + dist2 ** (0.5 * (p.lambda3 + 1.0)))            # eq 2 denominator
    # eq 2 is |v|^lambda2 (|d| + d.v_hat) inv3; its velocity gradient (eq 5) is alpha v + beta d,
    # alpha = |v|^(lambda2-2) (lambda2 |d| + (lambda2-1) d.v_hat) inv3, beta = |v|^(lambda2-1) inv3:
    # both bounded, so the gradient is 0 where v = 0 (note 3; there d.v = 0 as well).
    scaled = inv3 if p.lambda2 == 2.0 else inv3 * speed ** (p.lambda2 - 2.0)
    beta = np.multiply(scaled, speed, out=g[..., 4, :])
    np.multiply(beta, speed * dist + dv, out=g[..., 1, :])
    dv_hat = dv / np.maximum(speed, _TINY)
    np.multiply(scaled, p.lambda2 * dist + (p.lambda2 - 1.0) * dv_hat, out=g[..., 3, :])
    # dSDF_e/dr_s = f d with f = lambda1 |d|^(lambda1-2) / (eps + |d|^lambda1)^2, d = r_j - r_s.
    f = np.multiply(p.lambda1 * inv1, inv1, out=g[..., 2, :])
    if p.lambda1 != 2.0:
        f *= dist2 ** (0.5 * p.lambda1 - 1.0)

    mom = g @ weights                                            # int s^k g ds, k = 0, 1, 2 (B, L, m, 5, 3)
    sdf = mom[..., 0, 0].sum(axis=1)                             # eq 3, summed over links (B, m)
    ddf = mom[..., 1, 0].sum(axis=1)

    # Gradients: int g(s) x(s) . ((1 - s) J_a + s J_b) ds with x(s) = d0 - s u (for f and beta)
    # or va + s w (for alpha): per segment end, moments times the vectors [d0, -u, va, w].
    at_a = mom[..., 2:, :2] - mom[..., 2:, 1:]                   # int (1 - s) s^k g, k = 0, 1
    at_b = mom[..., 2:, 1:]                                      # int s s^k g
    coef = np.zeros((n_batch, n_links, n_points, 2, 2, 4))       # (sdf | ddf, end a | b, vector)
    coef[..., 0, 0, :2], coef[..., 0, 1, :2] = at_a[..., 0, :], at_b[..., 0, :]
    coef[..., 1, 0, :2], coef[..., 1, 1, :2] = at_a[..., 2, :], at_b[..., 2, :]
    coef[..., 1, 0, 2:], coef[..., 1, 1, 2:] = at_a[..., 1, :], at_b[..., 1, :]
    vectors = np.empty((n_batch, n_links, n_points, 4, 3))
    vectors[..., 0, :] = d0
    vectors[..., 1, :] = -u[:, :, None]
    vectors[..., 2, :] = va[:, :, None]
    vectors[..., 3, :] = w[:, :, None]
    end_vectors = coef.reshape(n_batch, n_links, n_points, 4, 4) @ vectors   # (B, L, m, 4, 3)
    # Contract with the stacked [J_a; J_b] and sum over links: (B, 2m, 6L) @ (B, 6L, n).
    end_vectors = end_vectors.reshape(n_batch, n_links, n_points * 2, 6).transpose(0, 2, 1, 3)
    grads = end_vectors.reshape(n_batch, n_points * 2, n_links * 6) @ jab
    grads = grads.reshape(n_batch, n_points, 2, n_joints)
    return sdf, ddf, grads[:, :, 0], grads[:, :, 1]
