"""Unit quaternions (x, y, z, w), scalar last, of rotation matrices.

Written here because ``pinocchio.Quaternion(R)`` leaks about 80 bytes per construction
(eigenpy 3.13, pin 4.1: measured by scripts/soak.py), which matters at one call per 4 ms step.
"""

from __future__ import annotations

import math

import numpy as np

from dfgym._jit import njit


def quaternion_from_matrix(rotation) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (3, 3), with w >= 0 (Shepperd's method: the largest of
    w^2, x^2, y^2, z^2 is computed first, so no division by a small number)."""
    try:
        matrix = np.array(rotation, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("rotation must be a 3 x 3 array of real numbers") from None
    if matrix.shape != (3, 3) or not np.isfinite(matrix).all():
        raise ValueError(f"rotation must be a finite 3 x 3 matrix, got shape {matrix.shape}")
    return quaternion_of(matrix)


@njit
def quaternion_of(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """:func:`quaternion_from_matrix` compiled, for a C-contiguous float64 (3, 3) array."""
    r00, r01, r02 = rotation[0, 0], rotation[0, 1], rotation[0, 2]
    r10, r11, r12 = rotation[1, 0], rotation[1, 1], rotation[1, 2]
    r20, r21, r22 = rotation[2, 0], rotation[2, 1], rotation[2, 2]
    trace = r00 + r11 + r22
    if trace > max(r00, r11, r22):
        w = 0.5 * math.sqrt(1.0 + trace)
        f = 0.25 / w
        x, y, z = (r21 - r12) * f, (r02 - r20) * f, (r10 - r01) * f
    elif r00 >= r11 and r00 >= r22:
        x = 0.5 * math.sqrt(1.0 + r00 - r11 - r22)
        f = 0.25 / x
        y, z, w = (r01 + r10) * f, (r02 + r20) * f, (r21 - r12) * f
    elif r11 >= r22:
        y = 0.5 * math.sqrt(1.0 - r00 + r11 - r22)
        f = 0.25 / y
        x, z, w = (r01 + r10) * f, (r12 + r21) * f, (r02 - r20) * f
    else:
        z = 0.5 * math.sqrt(1.0 - r00 - r11 + r22)
        f = 0.25 / z
        x, y, w = (r02 + r20) * f, (r12 + r21) * f, (r10 - r01) * f
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    return x, y, z, w
