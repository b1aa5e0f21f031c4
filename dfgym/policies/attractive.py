"""The attractive potential shared by every policy (section 4; eq 18-19).

    U = 1/2 s / (s + zeta),   s = e^T K e,   K = blkdiag(k_p I, k_o I)                  (eq 18)
    -(grad U)^T = zeta J^T / (s + zeta)^2 blkdiag(k_p I, k_o/2 I) [e_p; e_o]             (eq 19)

``e = v^d - v(q)`` stacks the position error e_p and the difference of the unit quaternions
(eta, eps) of goal and end effector, so its orientation part of s is
``k_o |quat_d - quat|^2 = 2 k_o (1 - eta eta_d - eps . eps_d)``; eq 19 is its exact gradient,
with ``e_o = eta eps_d - eta_d eps + eps x eps_d`` and J the geometric Jacobian (world axes). The
goal quaternion's sign is chosen so that ``eta eta_d + eps . eps_d >= 0`` (the nearer of the
two quaternions of the goal orientation).

Goals: (2,) planar end-effector (x, y); (3,) position; (7,) position and unit quaternion
(x, y, z, w), scalar last. Section 4's U = 1/2 |e|^2 / (|e|^2 + 1) is k_p = 1, zeta = 1.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dfgym._jit import njit
from dfgym.models import KinematicsResult
from dfgym.rotations import quaternion_of

GOAL_SIZES = (2, 3, 7)


class AttractiveTerm(NamedTuple):
    """U (eq 18), -(grad U)^T (eq 19, shape (n,)) and the position error e_p at one configuration."""

    potential: float
    minus_gradient: np.ndarray
    position_error: np.ndarray


def attractive(kin: KinematicsResult, goal: np.ndarray, k_p: float, k_o: float, zeta: float) -> AttractiveTerm:
    """U and -(grad U)^T of eq 18-19 for a goal of size 2, 3 or 7 (see the module docstring)."""
    minus_gradient, e_p = np.empty(kin.ee_jacobian.shape[1]), np.empty(min(goal.shape[0], 3))
    goal = np.array(goal, dtype=np.float64)  # C-contiguous and writeable: one compiled signature
    potential = attractive_into(kin.ee_position, kin.ee_rotation, kin.ee_jacobian, goal, k_p, k_o, zeta,
                                minus_gradient, e_p)
    return AttractiveTerm(potential, minus_gradient, e_p)


@njit
def attractive_into(position, rotation, jac, goal, k_p, k_o, zeta, minus_gradient, e_p) -> float:
    """U (eq 18) at the end-effector pose (``position``, ``rotation``, geometric Jacobian
    ``jac``), with -(grad U)^T (eq 19) into ``minus_gradient`` (n,) and the position error
    into ``e_p``, for a goal of size 2, 3 or 7 (module docstring): the compiled controllers' entry."""
    if goal.shape[0] == 7:
        return _pose_terms(position, rotation, goal, jac, k_p, k_o, zeta, minus_gradient, e_p)
    return _point_terms(position, goal, jac, k_p, zeta, minus_gradient, e_p)


@njit
def attractive_potential(position, rotation, jac, goal, k_p, k_o, zeta) -> float:
    """U of eq 18 alone (:func:`attractive_into` without its outputs): the storage function's term."""
    return attractive_into(position, rotation, jac, goal, k_p, k_o, zeta, np.empty(jac.shape[1]),
                           np.empty(min(goal.shape[0], 3)))


@njit
def _point_terms(position, goal, jac, k_p, zeta, minus_gradient, e_p) -> float:
    """Eq 18-19 for a position goal of size 2 (planar: x, y) or 3: U, and -(grad U)^T into
    ``minus_gradient`` and the position error into ``e_p``."""
    s = 0.0
    for i in range(goal.shape[0]):
        e_p[i] = goal[i] - position[i]
        s += e_p[i] * e_p[i]
    s *= k_p
    factor = zeta / (s + zeta) ** 2
    for j in range(jac.shape[1]):
        total = 0.0
        for i in range(goal.shape[0]):
            total += k_p * e_p[i] * jac[i, j]
        minus_gradient[j] = factor * total
    return 0.5 * s / (s + zeta)


@njit
def _pose_terms(position, rotation, goal, jac, k_p, k_o, zeta, minus_gradient, e_p) -> float:
    """Eq 18-19 for a pose goal (position, quaternion x, y, z, w): U, and -(grad U)^T into
    ``minus_gradient`` and the position error into ``e_p``."""
    x, y, z, w = quaternion_of(rotation)
    xd, yd, zd, wd = goal[3], goal[4], goal[5], goal[6]
    if x * xd + y * yd + z * zd + w * wd < 0.0:
        xd, yd, zd, wd = -xd, -yd, -zd, -wd
    for i in range(3):
        e_p[i] = goal[i] - position[i]
    px, py, pz = e_p[0], e_p[1], e_p[2]
    s = k_p * (px * px + py * py + pz * pz) + k_o * ((xd - x) ** 2 + (yd - y) ** 2 + (zd - z) ** 2 + (wd - w) ** 2)
    h = 0.5 * k_o  # e_o = eta eps_d - eta_d eps + eps x eps_d, eta = w, eps = (x, y, z)
    weighted = (k_p * px, k_p * py, k_p * pz, h * (w * xd - wd * x + y * zd - z * yd),
                h * (w * yd - wd * y + z * xd - x * zd), h * (w * zd - wd * z + x * yd - y * xd))
    factor = zeta / (s + zeta) ** 2
    for j in range(jac.shape[1]):
        total = 0.0
        for i in range(6):
            total += weighted[i] * jac[i, j]
        minus_gradient[j] = factor * total
    return 0.5 * s / (s + zeta)
