"""The danger field of a robot's wire model (paper eq 1-7), compiled with numba.

The elementary fields of a robot point ``r_s`` moving at ``v_s``, seen from a point ``r_j``
(``d = r_j - r_s``), are

    SDF_e = 1 / (eps + |d|^lambda1)                                          (eq 1)
    DDF_e = |v_s|^(lambda2 - 1) (|d| |v_s| + d . v_s) / (eps + |d|^(lambda3 + 1))  (eq 2)

and the cumulative field of a link is their integral over its wire-model segment
``r_s(s) = a + s (b - a)``, ``s in [0, 1]`` (eq 3), summed over links. :func:`danger_field`
returns, at every point, SDF, DDF, the gradient dSDF/dq and the velocity gradient dDDF/dqd
(eq 5), with dDDF/dqd = 0 where v_s = 0 (note 3). :func:`field_into` is the same computation
for one configuration into preallocated outputs, without checks, and :func:`field_of` the
same at a ``RobotModel.kinematics`` result (what ``env.step`` and the controllers call).

Method (``dfgym._field_kernel``, one link-point pair at a time)
---------------------------------------------------------------
Static field for lambda1 = 2, in closed form: with ``d0 = r_j - a``, ``d1 = r_j - b``,
``q0 = eps + |d0|^2``, ``q1 = eps + |d1|^2``, ``e = eps + d0 . d1`` and
``k^2 = q0 q1 - e^2 = |d0 x d1|^2 + eps |b - a|^2``,

    SDF = atan2(k, e) / k,
    dSDF/da = c (q1 d0 - e d1) + d1 / (q0 q1),   dSDF/db = c (q0 d1 - e d0) + d0 / (q0 q1),

``c = (SDF - e / (q0 q1)) / k^2``, taken from its series in ``k^2 / e^2`` where that cancels
(short segments seen from afar, zero-length segments).

A link at rest (both ends' velocities exactly zero: every link under FIRAS's static field, and
a segment on the first joint's axis, as the Panda's first) then has nothing more: DDF and
dDDF/dqd vanish (eq 2, note 3), and no quadrature is run for it.

Everything else is Gauss-Legendre quadrature with error-controlled orders. The integrands
are analytic in s except at known complex points: the branch points of |d| at
``s0 +- i h / l`` (``s0`` the point's projection on the segment's line, ``h`` its distance
from it, ``l`` the segment length), the zeros of ``eps + |d|^lambda`` (lambda = lambda3 + 1,
and lambda1 unless closed form) and the branch points of |v_s| at ``sv +- i width_v`` (``sv``
the slowest point of the line, ``width_v = min |v_s| / |v_b - v_a|``). A piece gets the
smallest tabulated order n with ``n ln(rho) >= DIGITS`` (12), ``rho`` the Bernstein ellipse of
the nearest singularity in the piece's variable (GL error ~ rho^(-2n)); a sinh-mapped piece,
whose integrand grows like e^(c t) (|v_s|^lambda2 ds ~ cosh^(lambda2 + 1) t), needs the n that
makes rho^(-2n) e^(c (cosh ln rho - 1)) small on some ellipse inside that one. Per pair,
whichever needs fewer nodes, up to 40, of:

- plain pieces in s: [0, 1], cut at sv if |v_s| vanishes there (a kink narrower than 1e-6);
- one map ``s = sv + width_v sinh t``, cut at sv: it makes |v_s| ds = |w| width_v^2 cosh^2 t dt
  entire, so for integer lambda2 the kink of |v_s| disappears;

else two sinh maps about s0 (width ``sqrt(h^2 + eps^(2/lambda)) / l``) and sv, each cut at its
kink, four pieces. Where |v_s| vanishes on the segment (links through a fixed joint) and
lambda2 is not an integer, the pieces ending there are graded (t the cube of the node
variable, at least 16 nodes) against the algebraic end point |s - sv|^(lambda2 - 2). sinh and
cosh take one exp per node. DDF is integrated from eq 2 itself; dDDF/dqd from the factors
alpha, beta of eq 5, so Theorem 3.1 (eq 7, dDDF/dqd . qd = lambda2 DDF) relates two separately
coded integrands at the same nodes (it holds to rounding error; the tests also check it
against scipy's quadrature of eq 2).

Accuracy: 1e-6 relative or better against scipy's adaptive quadrature at every exponent set
(``tests/test_danger_field.py``; the measured errors are in docs/measurements.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from dfgym import _field_kernel as _kernel
from dfgym._checks import real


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


class DangerFieldResult(NamedTuple):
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
    configurations at once (in parallel) and gives results with a leading B.

    Raises ValueError naming the argument for a bad shape or a NaN/inf entry.
    """
    if not isinstance(params, DangerFieldParams):
        raise ValueError(f"params must be a DangerFieldParams, got {type(params).__name__}")
    a, b, ja, jb = _as_float_array("a", a), _as_float_array("b", b), _as_float_array("ja", ja), _as_float_array("jb", jb)
    qd, points = _as_float_array("qd", qd), _as_float_array("points", points)
    arrays = a, b, ja, jb, qd, points
    if a.ndim == 2 and b.ndim == 2 and ja.ndim == 3 and jb.ndim == 3 and qd.ndim == 1 and points.ndim == 2:
        m, n = points.shape[0], qd.shape[0]  # the kernel checks the sizes
        out = np.empty(m), np.empty(m), np.empty((m, n)), np.empty((m, n))
        total = _kernel.field_one(params.eps, params.lambda1, params.lambda2, params.lambda3, *arrays, *out)
    else:
        _check_shapes(*arrays)
        lead, m, n = a.shape[:-2], points.shape[-2], qd.shape[-1]
        out = np.empty((*lead, m)), np.empty((*lead, m)), np.empty((*lead, m, n)), np.empty((*lead, m, n))
        total = _kernel.field_batch(params.eps, params.lambda1, params.lambda2, params.lambda3,
                                    a, b, ja, jb, qd, points if points.ndim == 3 else points[None], *out)
    # Non-finite input always reaches the output, so one check of its sum covers all of it.
    if not math.isfinite(total):
        _check_shapes(*arrays)
        for name, x in zip(_ARGS, arrays):
            if not np.isfinite(x).all():
                raise ValueError(f"{name} must be finite (it contains NaN or inf)")
        raise ValueError("danger field overflowed: inputs are finite but too large")
    return DangerFieldResult(*out)


def field_into(params: DangerFieldParams, a, b, ja, jb, qd, points, sdf, ddf, grad_sdf, ddf_dqd) -> float:
    """The core of :func:`danger_field` for one configuration, without checks, into outputs.

    For a control loop: all arguments C-contiguous, writeable float64 NumPy arrays of the
    shapes of :func:`danger_field` (unbatched), outputs ``sdf``, ``ddf`` (m,) and ``grad_sdf``,
    ``ddf_dqd`` (m, n) preallocated; only the sizes are checked (other dtypes or layouts
    compile a new signature, ~5 s; other numbers of dimensions do not compile). Returns the sum
    of all outputs, not finite if any input was not or a size did not match (nothing is written
    then).
    """
    return _kernel.field_one(params.eps, params.lambda1, params.lambda2, params.lambda3, a, b, ja, jb, qd, points, sdf, ddf, grad_sdf, ddf_dqd)


def field_of(params: DangerFieldParams, kin, qd, points) -> DangerFieldResult:
    """:func:`danger_field` at a :meth:`dfgym.models.RobotModel.kinematics` result, for control
    loops: the wire model's shapes are trusted (its arrays already have the kernels' layout);
    ``qd`` (n,) and ``points`` (m, 3) are taken as float arrays. A wrong shape or a NaN/inf
    raises the ValueError of :func:`danger_field`, naming the argument.
    """
    qd, points = _as_float_array("qd", qd), _as_float_array("points", points)
    m, n = (points.shape[0] if points.ndim else 0), kin.ja.shape[-1]
    sdf, ddf, grad_sdf, ddf_dqd = np.empty(m), np.empty(m), np.empty((m, n)), np.empty((m, n))
    if qd.shape != (n,) or points.ndim != 2 or points.shape[1] != 3 or not math.isfinite(
            field_into(params, kin.a, kin.b, kin.ja, kin.jb, qd, points, sdf, ddf, grad_sdf, ddf_dqd)):
        return danger_field(params, kin.a, kin.b, kin.ja, kin.jb, qd, points)  # raises the right error
    return DangerFieldResult(sdf, ddf, grad_sdf, ddf_dqd)


_ARGS = ("a", "b", "ja", "jb", "qd", "points")
_FLOAT64 = np.dtype(np.float64)


def _as_float_array(name: str, value) -> np.ndarray:
    """``value`` as a C-contiguous, aligned, writeable float64 array: the one layout the kernels take."""
    if type(value) is not np.ndarray or value.dtype is not _FLOAT64:
        try:
            value = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be an array of real numbers") from None
    return value if value.flags.carray else np.array(value, order="C")  # carray: C-contiguous, aligned, writeable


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
