"""Closed-form surface distances between capsules, compiled.

Every collision shape that ``info["min_distance"]`` measures is a capsule: a segment widened
by a radius (a sphere is a capsule of zero length). The robots' links are capsules on their
wire-model segments (the danger field's segments, eq 3; see the URDFs), the human's bodies
capsules between skeleton keypoints, the planar posts vertical capsules. The surface distance
of two capsules is the distance of their segments minus both radii (negative: penetration
depth), which is what PyBullet's ``getClosestPoints`` returns for them (checked in
``tests/test_distances.py``).
"""

from __future__ import annotations

import math

import numpy as np

from dfgym._jit import njit

_TINY = 1e-300  # squared lengths below this are points


@njit
def _clamp01(x: float) -> float:
    return min(max(x, 0.0), 1.0)


@njit
def segment_distance(p0, p1, q0, q1) -> float:
    """Distance between the segments p0-p1 and q0-q1 (3-vectors), by the closest parameters
    (s, t) of the two lines clamped to [0, 1] (Ericson, Real-Time Collision Detection, 5.1.9)."""
    ux, uy, uz = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    vx, vy, vz = q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]
    wx, wy, wz = p0[0] - q0[0], p0[1] - q0[1], p0[2] - q0[2]
    a = ux * ux + uy * uy + uz * uz
    e = vx * vx + vy * vy + vz * vz
    f = vx * wx + vy * wy + vz * wz
    if a <= _TINY and e <= _TINY:
        s, t = 0.0, 0.0
    elif a <= _TINY:
        s, t = 0.0, _clamp01(f / e)
    else:
        c = ux * wx + uy * wy + uz * wz
        if e <= _TINY:
            s, t = _clamp01(-c / a), 0.0
        else:
            b = ux * vx + uy * vy + uz * vz
            denom = a * e - b * b  # >= 0, 0 for parallel segments
            s = _clamp01((b * f - c * e) / denom) if denom > 1e-15 * a * e else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = _clamp01(-c / a), 0.0
            elif t > 1.0:
                s, t = _clamp01((b - c) / a), 1.0
    dx = wx + s * ux - t * vx
    dy = wy + s * uy - t * vy
    dz = wz + s * uz - t * vz
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit
def capsules_distance(a, b, radii, ends, other_radii) -> float:
    """Smallest surface distance between capsules ``(a[i], b[i], radii[i])`` and capsules
    ``(ends[k, 0], ends[k, 1], other_radii[k])``; inf if either set is empty."""
    best = math.inf
    for i in range(a.shape[0]):
        for k in range(ends.shape[0]):
            d = segment_distance(a[i], b[i], ends[k, 0], ends[k, 1]) - radii[i] - other_radii[k]
            best = min(best, d)
    return best


def min_surface_distance(a, b, radii, ends, other_radii) -> float:
    """Smallest surface distance (m) between two sets of capsules; negative when they penetrate.

    ``a``, ``b``: (L, 3) segment ends and ``radii`` (L,) of the first set (a robot's links);
    ``ends``: (K, 2, 3) segment ends and ``other_radii`` (K,) of the second (obstacles, a
    human). Raises ValueError naming the argument for a bad shape, a non-finite entry or a
    negative radius.
    """
    a, b, radii, ends, other_radii = (
        checked_array(name, x, shape) for name, x, shape in (
            ("a", a, (-1, 3)), ("b", b, (-1, 3)), ("radii", radii, (-1,)),
            ("ends", ends, (-1, 2, 3)), ("other_radii", other_radii, (-1,)),
        )
    )
    if b.shape != a.shape or radii.shape != a.shape[:1]:
        raise ValueError(f"b must have the shape of a, {a.shape}, and radii ({a.shape[0]},); "
                         f"got {b.shape} and {radii.shape}")
    if other_radii.shape != ends.shape[:1]:
        raise ValueError(f"other_radii must have shape ({ends.shape[0]},), got {other_radii.shape}")
    for name, r in (("radii", radii), ("other_radii", other_radii)):
        if (r < 0.0).any():
            raise ValueError(f"{name} must be >= 0, got {r}")
    return float(capsules_distance(a, b, radii, ends, other_radii))


def checked_array(name: str, x, shape: tuple[int, ...]) -> np.ndarray:
    """``x`` as a new float64 array; ValueError naming ``name`` unless real, finite and of
    ``shape`` (-1: any size)."""
    try:
        x = np.array(x, dtype=np.float64)  # a writable C-contiguous copy: one signature
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers") from None
    if x.ndim != len(shape) or any(want not in (-1, got) for want, got in zip(shape, x.shape)):
        dims = ", ".join("n" if want == -1 else str(want) for want in shape)
        raise ValueError(f"{name} must have shape ({dims}), got {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{name} must be finite (it contains NaN or inf)")
    return x
