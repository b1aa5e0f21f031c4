"""The danger field of a robot's wire model (paper eq 1-7), in pure NumPy.

The elementary fields of a robot point ``r_s`` moving at ``v_s``, seen from a point ``r_j``
(``d = r_j - r_s``), are

    SDF_e = 1 / (eps + |d|^lambda1)                                          (eq 1)
    DDF_e = |v_s|^(lambda2 - 1) (|d| |v_s| + d . v_s) / (eps + |d|^(lambda3 + 1))  (eq 2)

and the cumulative field of a link is their integral over its wire-model segment
``r_s(s) = a + s (b - a)``, ``s in [0, 1]`` (eq 3), summed over links. :func:`danger_field`
returns, at every point, SDF, DDF, the gradient dSDF/dq and the velocity gradient dDDF/dqd
(eq 5), with dDDF/dqd = 0 where v_s = 0 (note 3).

Method
------
Static field for lambda1 = 2, in closed form: with ``d0 = r_j - a``, ``d1 = r_j - b``,
``q0 = eps + |d0|^2``, ``q1 = eps + |d1|^2``, ``e = eps + d0 . d1`` and
``k^2 = q0 q1 - e^2 = |d0 x d1|^2 + eps |b - a|^2``,

    SDF = atan2(k, e) / k,
    dSDF/da = c (q1 d0 - e d1) + d1 / (q0 q1),   dSDF/db = c (q0 d1 - e d0) + d0 / (q0 q1),

``c = (SDF - e / (q0 q1)) / k^2``, taken from its series in ``k^2 / e^2`` where that cancels
(short segments seen from afar, zero-length segments).

Kinetic field (and the static one for lambda1 != 2): Gauss-Legendre after sinh changes of
variable ``s = c + w sinh(t)`` that cancel the integrands' near-singular spots. One map is
about the projection ``s0`` of the point on the segment's line (the peak of 1 / (eps + |d|^2)
and the kink of |d|; ``w = sqrt(h^2 + eps^(2 / lambda)) / l``, ``h`` the point's distance from
the line, ``l`` the segment length, ``lambda = max(lambda1, lambda3 + 1)``: for lambda = 2 it
turns 1 / (eps + |d|^2) ds into dt / (l rho cosh t), analytic in a strip of half-width pi/2),
one about the slowest point ``sv`` (the kink of |v_s|, of width min |v_s| / |v_b - v_a|) where
that kink is 0.001 to 0.5 segments wide; a narrower one just gets a cut at sv. No map is
wider than its distance to the other kink, the two share [0, 1] at the midpoint of the kinks,
and each map's range is cut at its kink, or in its middle: four pieces of ``NODES`` nodes.
All integrands use the same nodes and DDF is ``ddf_dqd @ qd / lambda2`` from the same moments,
so Theorem 3.1 (eq 7) holds to rounding error whatever the quadrature error.

Measured error (``tests/test_danger_field.py`` and 800 random 3-D chains and planar-arm
configurations, against scipy's adaptive quadrature and 60-node runs): for points at least 2 cm
from every segment, eps in [1e-3, 1] and segments of 1 cm to 2.5 m, with the paper's exponents
the largest errors seen were 2e-14 (SDF, relative), 1e-13 (dSDF/dq, relative to its largest
entry), 4e-7 (DDF) and 7e-7 (dDDF/dqd, likewise); with the exponents (3, 2, 1), (2, 3, 2) and
(2.5, 2.5, 1.5) at most 4e-6 (SDF, DDF) and 3e-5 (the gradients).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dfgym._checks import real

NODES = 10
"""Gauss-Legendre nodes per sub-interval (four sub-intervals per link and point)."""

_GL_X, _GL_W = np.polynomial.legendre.leggauss(NODES)
_TINY = 1e-300  # floor of squared lengths and speeds before division
_MIN_WIDTH = 0.001  # kinks of |v_s| (min |v_s| / |w|, in segments) narrower than this are corners
_KINK_WIDTH = 0.5  # and wider ones than this are smooth
_CHUNK = 256  # configurations per pass of the batched core
# Coefficients of |d|^2, d . v_s, |v_s|^2 in 1, s, s^2 from d0 . (d0, -u, va, w) and from the
# link's Gram matrix of (u, va, w), row-major.
_COEF_POINT = np.zeros((4, 9))
_COEF_POINT[[0, 1, 2, 3], [0, 1, 3, 4]] = 1.0, 2.0, 1.0, 1.0
_COEF_LINK = np.zeros((9, 9))
_COEF_LINK[[0, 1, 2, 4, 5, 8], [2, 4, 5, 6, 7, 8]] = 1.0, -1.0, -1.0, 1.0, 2.0, 1.0
_SERIES = (2.0 / 3.0, -4.0 / 5.0, 6.0 / 7.0)  # (arctan x - x / (1 + x^2)) / x^3 in powers of x^2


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
            object.__setattr__(self, name, real(name, getattr(self, name), low, strict))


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
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):  # bad input is reported below instead
        if len(arrays[0]) <= _CHUNK:
            sdf, ddf, grads = _field(params, *arrays)
        else:  # chunks keep the node arrays in cache
            chunks = [
                _field(params, *(x if x.shape[0] == 1 else x[i : i + _CHUNK] for x in arrays))
                for i in range(0, len(arrays[0]), _CHUNK)
            ]
            sdf, ddf, grads = (np.concatenate(parts) for parts in zip(*chunks))
    # Non-finite input always reaches the output, so one check here covers all of it.
    if not np.isfinite(sdf.sum() + ddf.sum() + grads.sum()):
        for name, x in zip(_ARGS, arrays):
            if not np.isfinite(x).all():
                raise ValueError(f"{name} must be finite (it contains NaN or inf)")
        raise ValueError("danger field overflowed: inputs are finite but too large")
    if not batched:
        sdf, ddf, grads = sdf[0], ddf[0], grads[0]
    return DangerFieldResult(sdf, ddf, grads[..., 0, :], grads[..., 1, :])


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
    """Batched core: a, b (B, L, 3); ja, jb (B, L, 3, n); qd (B, n); points (B or 1, m, 3).

    Returns SDF and DDF (B, m) and the gradients dSDF/dq and dDDF/dqd stacked, (B, m, 2, n).
    """
    n_batch, n_links, _, n_joints = ja.shape
    n_points = points.shape[1]
    pairs = (n_batch, n_links, n_points)
    jab = np.concatenate([ja, jb], axis=2).reshape(n_batch, n_links * 6, n_joints)
    vab = (jab @ qd[:, :, None]).reshape(n_batch, n_links, 2, 3)
    basis = np.empty((n_batch, n_links, 3, 3))                   # rows u, va, w:
    u, va, w = basis[:, :, 0], basis[:, :, 1], basis[:, :, 2]    # r_s = a + s u, v_s = va + s w
    np.subtract(b, a, out=u)
    va[...] = vab[:, :, 0]
    np.subtract(vab[:, :, 1], va, out=w)
    gram = basis @ basis.swapaxes(-1, -2)
    l2 = np.maximum(gram[..., 0, 0, None], _TINY)                # (B, L, 1)
    va2, vaw, w2 = gram[..., 1, 1, None], gram[..., 1, 2, None], gram[..., 2, 2, None]
    vectors = np.empty((*pairs, 4, 3))                           # d0 = r_j - a, -u, va, w
    np.subtract(points[:, None], a[:, :, None], out=vectors[..., 0, :])
    np.negative(u[:, :, None], out=vectors[..., 1, :])
    vectors[..., 2:, :] = basis[:, :, None, 1:]
    proj = vectors[..., :1, :] @ vectors.swapaxes(-1, -2)        # d0 . (d0, -u, va, w)
    d02, d0u = proj[..., 0, 0], -proj[..., 0, 1]

    # Sinh maps (module docstring) about the kinks at the point's projection s0 and at the
    # slowest point sv; the one whose kink (clipped to [0, 1]) comes first covers [0, split].
    s0 = d0u / l2
    h2 = np.maximum(d02 - s0 * d0u, 0.0)                         # squared distance from the line
    width_d = np.sqrt((h2 + p.eps ** (2.0 / max(p.lambda1, p.lambda3 + 1.0))) / l2)
    w2_safe = np.maximum(w2, _TINY)
    sv = -vaw / w2_safe
    width_v = np.sqrt(np.maximum(va2 * w2 - vaw * vaw, 0.0)) / w2_safe   # min |v_s| / |w|
    # Narrower than _MIN_WIDTH the kink of |v_s| is a corner and a cut at sv suffices; wider
    # than _KINK_WIDTH |v_s| is smooth and needs no cut; in between it gets a map of its own.
    # Otherwise the second map is the one about s0 again.
    own_map = (width_v >= _MIN_WIDTH) & (width_v < _KINK_WIDTH)
    feat = np.empty((*pairs, 3, 2))                              # (kink, centre, width) x (s0, sv)
    s0c = np.minimum(np.maximum(s0, 0.0), 1.0)
    feat[..., 0, 0] = s0c
    feat[..., 0, 1] = np.where(width_v < _KINK_WIDTH, np.minimum(np.maximum(sv, 0.0), 1.0), s0c)
    feat[..., 1, 0], feat[..., 1, 1] = s0, np.where(own_map, sv, s0)
    feat[..., 2, 0], feat[..., 2, 1] = width_d, np.where(own_map, width_v, width_d)
    # No map wider than its distance to the other kink, which so stays resolved too.
    np.minimum(feat[..., 2, :], np.hypot((s0 - feat[..., 1, 1])[..., None], feat[..., 2, ::-1]), out=feat[..., 2, :])
    feat = np.where((s0c <= feat[..., 0, 1])[..., None, None], feat, feat[..., ::-1])
    ends = np.empty((*pairs, 2, 3))                              # per map: start, cut, stop
    split = 0.5 * (feat[..., 0, 0] + feat[..., 0, 1])
    # Each map's range is cut at its kink, or in its middle if the kink is not inside.
    ends[..., 0, 0], ends[..., 0, 2], ends[..., 1, 0], ends[..., 1, 2] = 0.0, split, split, 1.0
    start, kinks, stop = ends[..., 0], feat[..., 0, :], ends[..., 2]
    ends[..., 1] = np.where((kinks > start) & (kinks < stop), kinks, 0.5 * (start + stop))
    centre, width = feat[..., 1, :, None], feat[..., 2, :, None]   # (B, L, m, 2, 1)
    t_ends = np.arcsinh((ends - centre) / width)
    half = 0.5 * (t_ends[..., 1:] - t_ends[..., :-1])            # (B, L, m, 2, 2)
    t = (t_ends[..., :-1] + half)[..., None] + half[..., None] * _GL_X   # (B, L, m, 2, 2, K)
    powers = np.empty((*pairs, 3, 4 * NODES))                    # 1, s, s^2 at the nodes
    powers[..., 0, :] = 1.0
    s = powers[..., 1, :].reshape(t.shape)
    np.multiply(width[..., None], np.sinh(t), out=s)
    np.add(s, centre[..., None], out=s)
    np.multiply(powers[..., 1, :], powers[..., 1, :], out=powers[..., 2, :])

    # |d|^2, d . v_s and |v_s|^2 at the nodes, from their coefficients in 1, s, s^2: linear in
    # the projections d0 . (d0, -u, va, w) and the link's Gram matrix.
    coef = (proj.reshape(-1, 4) @ _COEF_POINT).reshape(*pairs, 3, 3)
    coef += (gram.reshape(-1, 9) @ _COEF_LINK).reshape(n_batch, n_links, 1, 3, 3)
    values = coef @ powers
    np.maximum(values[..., ::2, :], 0.0, out=values[..., ::2, :])
    dist2, dv, speed2 = values[..., 0, :], values[..., 1, :], values[..., 2, :]
    dist, speed = np.sqrt(dist2), np.sqrt(speed2)
    closed = p.lambda1 == 2.0
    g = np.empty((*pairs, 2 if closed else 4, 4 * NODES))       # beta, alpha (, f, sdf_e)
    inv3 = 1.0 / (p.eps + (dist2 if p.lambda3 == 1.0 else dist2 ** (0.5 * (p.lambda3 + 1.0))))
    # eq 2 is |v|^lambda2 (|d| + d.v_hat) inv3; its velocity gradient (eq 5) is alpha v + beta d,
    # alpha = |v|^(lambda2-2) (lambda2 |d| + (lambda2-1) d.v_hat) inv3, beta = |v|^(lambda2-1) inv3:
    # both bounded, so the gradient is 0 where v = 0 (note 3; there d.v = 0 as well).
    scaled = inv3 if p.lambda2 == 2.0 else inv3 * speed ** (p.lambda2 - 2.0)
    np.multiply(scaled, speed, out=g[..., 0, :])
    np.multiply(scaled, p.lambda2 * dist + (p.lambda2 - 1.0) * (dv / np.maximum(speed, _TINY)), out=g[..., 1, :])
    if not closed:  # eq 1 and f = lambda1 |d|^(lambda1-2) / (eps + |d|^lambda1)^2, dSDF_e/dr_s = f d
        sdf_e = np.divide(1.0, p.eps + dist2 ** (0.5 * p.lambda1), out=g[..., 3, :])
        np.multiply(p.lambda1 * sdf_e, sdf_e * dist2 ** (0.5 * p.lambda1 - 1.0), out=g[..., 2, :])
    g *= ((half * width)[..., None] * _GL_W * np.cosh(t)).reshape(*pairs, 1, 4 * NODES)
    mom = g @ powers.swapaxes(-1, -2)                            # int s^k g ds, k = 0, 1, 2

    # Gradients: int g(s) x(s) . ((1 - s) J_a + s J_b) ds with x(s) = d0 - s u (for f and beta)
    # or va + s w (for alpha): per segment end, moments times the vectors [d0, -u, va, w].
    at_a = mom[..., :2] - mom[..., 1:]                           # int (1 - s) s^k g, k = 0, 1
    at_b = mom[..., 1:]                                          # int s s^k g
    ecoef = np.empty((*pairs, 4, 4))                             # (sdf | ddf) x (end a | b), vector
    ecoef[..., 2, :] = at_a[..., :2, :].reshape(*pairs, 4)
    ecoef[..., 3, :] = at_b[..., :2, :].reshape(*pairs, 4)
    ecoef[..., :2, 2:] = 0.0
    if closed:
        sdf = _static_closed_form(p.eps, l2, d02, d0u, ecoef[..., :2, :2])
    else:
        sdf = mom[..., 3, 0].sum(axis=1)
        ecoef[..., 0, :2], ecoef[..., 1, :2] = at_a[..., 2, :], at_b[..., 2, :]
    # Contract with the stacked [J_a; J_b] and sum over links: (B, 2m, 6L) @ (B, 6L, n).
    end_vectors = (ecoef @ vectors).reshape(n_batch, n_links, n_points * 2, 6).transpose(0, 2, 1, 3)
    grads = (end_vectors.reshape(n_batch, n_points * 2, n_links * 6) @ jab).reshape(n_batch, n_points, 2, n_joints)
    ddf = (grads[:, :, 1] * qd[:, None]).sum(axis=-1) / p.lambda2  # eq 7
    return sdf, ddf, grads


def _static_closed_form(eps, l2, d02, d0u, grad_coef):
    """SDF for lambda1 = 2 (module docstring), summed over links, and in ``grad_coef``
    (B, L, m, 2, 2) the coefficients on d0 and -u of dSDF/da and dSDF/db (rows)."""
    q0 = eps + d02                                               # eps + |d0|^2, d0 = r_j - a
    e = q0 - d0u                                                 # eps + d0 . d1, d1 = r_j - b
    q1 = e + (l2 - d0u)                                          # eps + |d1|^2
    q01 = q0 * q1
    k2 = np.maximum(l2 * q0 - d0u * d0u, _TINY)                  # |d0 x u|^2 + eps l^2
    k = np.sqrt(k2)
    ratio = np.arctan2(k, e) / k
    c = (ratio - e / q01) / k2
    small = 1e4 * k2 < e * np.abs(e)                             # k^2 / e^2 < 1e-4, e > 0
    if small.any():
        x2, e_small = k2[small] / (e[small] * e[small]), e[small]
        c[small] = (_SERIES[0] + x2 * (_SERIES[1] + x2 * _SERIES[2])) / (e_small * e_small * e_small)
    cross = 1.0 / q01 - c * e                                    # on d1 of dSDF/da, d0 of dSDF/db
    grad_coef[..., 0, 0] = cross + c * q1                        # d1 = d0 - u
    grad_coef[..., 0, 1] = cross
    grad_coef[..., 1, 0] = cross + c * q0
    grad_coef[..., 1, 1] = c * q0
    return ratio.sum(axis=1)
