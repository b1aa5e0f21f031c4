"""The FIRAS artificial-potential baseline of eq 17, as a controller and as a planner (Fig. 3).

    U_rep(q) = eta sum_j (SDF_j - SDF_t)^2 over the points with SDF_j >= SDF_t      (eq 17)

added to the attractive gamma U of eq 18; the controller applies -grad(gamma U + U_rep)^T - K_D qd
(+ g(q) on torque arms), and :func:`firas_descent` runs steepest descent in configuration space
on section 4's potential (eta = 1, SDF_t = ``sdf_threshold``, 5 by default: the planar case).
The repulsion gain eta is 1 in the paper. The threshold SDF_t is either given (section 4: 5) or
derived from an influence distance rho_0 as in Khatib's FIRAS, whose repulsion acts within rho_0
of the obstacle: :func:`influence_threshold`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from dfgym._checks import boolean, integer, positive
from dfgym._field_kernel import field_arrays
from dfgym._jit import njit
from dfgym.danger_field import DangerFieldParams, danger_field, field_of
from dfgym.distances import capsules_distance
from dfgym.models import KinematicsResult, RobotModel
from dfgym.planar_scenarios import FIRAS_SDF_THRESHOLD
from dfgym.policies.attractive import attractive
from dfgym.policies.base import Policy, add_attractive_damping, check_gain, paper_default, spec_default
from dfgym.robots import ROBOTS


def repulsion(params: DangerFieldParams, kin: KinematicsResult, points: np.ndarray, sdf_threshold: float,
              gain: float = 1.0):
    """U_rep of eq 17 (with repulsion gain ``gain``) and its gradient (n,) at the configuration of ``kin``."""
    gradient = np.zeros(kin.ja.shape[-1])
    if not len(points):
        return 0.0, gradient
    field = field_of(params, kin, np.zeros(kin.ja.shape[-1]), points)
    return _repulsion_terms(field.sdf, field.grad_sdf, sdf_threshold, gain, gradient), gradient


@njit
def _repulsion_terms(sdf, grad_sdf, sdf_threshold, gain, gradient) -> float:
    """U_rep of eq 17 from the points' SDF (m,) and dSDF/dq (m, n), with its gradient added into
    ``gradient`` (n,)."""
    potential = 0.0
    for j in range(sdf.shape[0]):
        excess = max(sdf[j] - sdf_threshold, 0.0)
        potential += excess * excess
        for i in range(gradient.shape[0]):
            gradient[i] += 2.0 * gain * excess * grad_sdf[j, i]
    return gain * potential


@njit
def _add_firas_law(a, b, ja, jb, position, rotation, jac, goal, qd, points, k_d, gamma, k_p, k_o, zeta,
                   eps, lam1, lam2, lam3, sdf_threshold, gain, out) -> None:
    """out += -grad(gamma U + U_rep)^T - K_D qd (eq 17-19), U_rep from the static field (eq 1,
    3) of the wire model (a, b, ja, jb) at ``points``; ``out`` holds the compensation term."""
    n = qd.shape[0]
    gradient = np.zeros(n)
    if points.shape[0]:
        total, sdf, _, grad_sdf, _ = field_arrays(eps, lam1, lam2, lam3, a, b, ja, jb, np.zeros(n), points)
        if math.isfinite(total):
            _repulsion_terms(sdf, grad_sdf, sdf_threshold, gain, gradient)
        else:  # a non-finite input: a non-finite command, which Policy.command names
            gradient[:] = np.nan
    add_attractive_damping(position, rotation, jac, goal, qd, k_d, gamma, k_p, k_o, zeta, gradient, out)


@functools.lru_cache(maxsize=32)
def influence_threshold(name: str, urdf_path, ee_frame: str, params: DangerFieldParams, distance: float,
                        configurations: tuple[tuple[float, ...], ...]) -> float:
    """SDF_t of eq 17 for influence distance ``distance`` (rho_0, m, from the wire model): the
    median SDF (eq 1, 3) the robot of ``RobotModel(name, urdf_path, ee_frame)`` induces at the
    points rho_0 from its nearest segment, at ``configurations`` and, around each segment, 16
    directions normal to it at 5 places along it. The field falls with distance, so the
    repulsion acts within about rho_0 (earlier in a fold of the arm, later beside one link)."""
    distance = positive("influence_distance", distance)
    model = RobotModel(name, urdf_path, ee_frame)
    kins = [model.kinematics(np.array(q, dtype=np.float64)) for q in configurations]
    a, b, ja, jb = (np.stack([getattr(k, name) for k in kins]) for name in ("a", "b", "ja", "jb"))
    axis = b - a  # (B, L, 3)
    unit = axis / np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
    helper = np.where(np.abs(unit[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    e1 = np.cross(unit, helper)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(unit, e1)
    angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    normals = np.cos(angles)[:, None, None, None] * e1 + np.sin(angles)[:, None, None, None] * e2  # (16, B, L, 3)
    along = np.linspace(0.0, 1.0, 5)[:, None, None, None, None]
    points = a + along * axis + distance * normals[None]  # (5, 16, B, L, 3)
    points = np.moveaxis(points, 2, 0).reshape(len(kins), -1, 3)  # (B, m, 3)
    field = danger_field(params, a, b, ja, jb, np.zeros((len(kins), model.nq)), points)
    # keep the points rho_0 from their nearest segment (a point is a capsule of length and radius 0)
    zero_radii, no_radius = np.zeros(a.shape[1]), np.zeros(1)
    nearest = np.array([[capsules_distance(a[c], b[c], zero_radii, np.array([[p, p]]), no_radius) for p in points[c]]
                        for c in range(len(kins))])
    return float(np.median(field.sdf[nearest >= distance - 1e-9]))


class FirasController(Policy):
    """-grad(gamma U + U_rep)^T - K_D qd (+ g(q) on torque arms); acceleration reference otherwise.

    ``repulsion_gain`` is eta of eq 17; its threshold SDF_t is ``sdf_threshold`` or, from an
    ``influence_distance`` rho_0 (m), :func:`influence_threshold` at the robot's home
    configuration (give at most one; defaults: the robot spec's, the planar arm's section 4's
    SDF_t = 5). :meth:`storage` adds U_rep. An eta above the spec's ``max_gains`` is refused
    (:func:`~dfgym.policies.base.check_gain`) unless ``allow_unstable=True``.
    """

    name = "firas"
    uses_points = True

    def __init__(self, robot_model, danger_field_params, action_scale, control_mode, *,
                 sdf_threshold: float | None = None, influence_distance: float | None = None,
                 repulsion_gain: float | None = None, allow_unstable: bool = False, **gains):
        super().__init__(robot_model, danger_field_params, action_scale, control_mode, **gains)
        if sdf_threshold is not None and influence_distance is not None:
            raise ValueError("give sdf_threshold or influence_distance, not both")
        if sdf_threshold is None and influence_distance is None:
            sdf_threshold = spec_default(self.robot.name, "sdf_threshold")
            if sdf_threshold is None:
                influence_distance = self.paper_default("influence_distance", None)
        #: rho_0 (m), or None where SDF_t was given
        self.influence_distance = influence_distance
        if sdf_threshold is None:
            robot = self.robot
            if robot.name not in ROBOTS:
                raise ValueError(f"influence_distance needs robot {robot.name!r}'s spec (its home); pass sdf_threshold")
            sdf_threshold = influence_threshold(robot.name, robot.urdf_path, robot.ee_frame, self.danger_field_params,
                                                positive("influence_distance", influence_distance),
                                                (tuple(ROBOTS[robot.name].home),))
        self.sdf_threshold = positive("sdf_threshold", sdf_threshold)
        self.repulsion_gain = positive("repulsion_gain", self.paper_default("repulsion_gain", repulsion_gain))
        if not boolean("allow_unstable", allow_unstable):
            check_gain(self.robot.name, self.name, "repulsion_gain", self.repulsion_gain)

    def _command(self, obs) -> np.ndarray:
        kin = self.robot.kinematics(obs["q"])
        out = self._compensation(kin, obs)
        p = self.danger_field_params
        _add_firas_law(kin.a, kin.b, kin.ja, kin.jb, kin.ee_position, kin.ee_rotation, kin.ee_jacobian, obs["goal"],
                       obs["qd"], obs["points"], self.k_d, self.gamma, self.k_p, self.k_o, self.zeta, p.eps, p.lambda1,
                       p.lambda2, p.lambda3, self.sdf_threshold, self.repulsion_gain, out)
        return out

    def _extra_potential(self, kin: KinematicsResult, obs) -> float:
        return repulsion(self.danger_field_params, kin, obs["points"], self.sdf_threshold, self.repulsion_gain)[0]


@dataclass(frozen=True)
class FirasDescent:
    """Result of :func:`firas_descent`: ``path`` (K, n) of accepted iterates from q0, the final
    potential gamma U + U_rep, its gradient norm and the end-effector error norm."""

    path: np.ndarray
    potential: float
    gradient_norm: float
    error: float


def firas_descent(
    robot: RobotModel,
    goal,
    points,
    q0,
    danger_field_params: DangerFieldParams,
    *,
    gamma: float | None = None,
    k_p: float | None = None,
    k_o: float | None = None,
    zeta: float | None = None,
    sdf_threshold: float = FIRAS_SDF_THRESHOLD,
    step: float = 1e-2,
    iterations: int = 6000,
    gradient_tol: float = 1e-9,
) -> FirasDescent:
    """Steepest descent on gamma U + U_rep (eq 17-18) from ``q0`` in configuration space.

    Each iteration tries ``q - h grad`` projected onto the joint limits and accepts it on
    Armijo's condition (then h grows by 1.5, up to 1), else halves h. Stops after
    ``iterations`` or when the gradient norm falls below ``gradient_tol``. ``gamma``, ``k_p``,
    ``k_o``, ``zeta`` default to the paper's values for the robot (section 4 or 6).
    """
    goal = np.asarray(goal, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    q = np.asarray(q0, dtype=np.float64).copy()
    gamma, k_p, k_o, zeta = (positive(name, paper_default(robot.name, name, value))
                             for name, value in (("gamma", gamma), ("k_p", k_p), ("k_o", k_o), ("zeta", zeta)))
    sdf_threshold = positive("sdf_threshold", sdf_threshold)
    positive("step", step)
    iterations = integer("iterations", iterations, 0)

    def evaluate(q):
        kin = robot.kinematics(q)
        att = attractive(kin, goal, k_p, k_o, zeta)
        rep, grad_rep = repulsion(danger_field_params, kin, points, sdf_threshold)
        return gamma * att.potential + rep, grad_rep - gamma * att.minus_gradient, float(np.linalg.norm(att.position_error))

    value, grad, error = evaluate(q)
    path = [q.copy()]
    h = step
    for _ in range(iterations):
        if np.linalg.norm(grad) < gradient_tol:
            break
        trial = np.clip(q - h * grad, robot.q_lower, robot.q_upper)
        t_value, t_grad, t_error = evaluate(trial)
        if t_value <= value - 1e-4 * grad @ (q - trial):
            q, value, grad, error = trial, t_value, t_grad, t_error
            path.append(q.copy())
            h = min(1.5 * h, 1.0)
        else:
            h *= 0.5
    return FirasDescent(np.array(path), float(value), float(np.linalg.norm(grad)), error)
