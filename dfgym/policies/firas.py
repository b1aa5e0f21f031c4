"""The FIRAS artificial-potential baseline of eq 17, as a controller and as a planner (Fig. 3).

    U_rep(q) = k_rep sum_j (SDF_j - SDF_t)^2 over the points with SDF_j >= SDF_t      (eq 17)

added to the attractive gamma U of eq 18; the controller applies -grad(gamma U + U_rep)^T - K_D qd
(+ g(q) on torque arms), and :func:`firas_descent` runs steepest descent on the same potential
in configuration space. The paper's eq 17 has k_rep = 1 and SDF_t = 5 (section 4). Here
``repulsion_gain`` is k_rep and the threshold comes from an influence distance rho_0 (Khatib's:
the repulsion acts where an obstacle is nearer than that), as the field one link sees there
(:func:`influence_threshold`); defaults per robot in its spec, from measurements.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dfgym._checks import integer, non_negative, positive
from dfgym.danger_field import DangerFieldParams, danger_field, field_of
from dfgym.models import KinematicsResult, RobotModel
from dfgym.policies.attractive import attractive
from dfgym.policies.base import Policy, paper_default


def influence_threshold(robot: RobotModel, params: DangerFieldParams, distance: float) -> float:
    """SDF_t for the influence distance rho_0 = ``distance`` (m): the static field (eq 1) of the
    robot's longest wire-model segment at a point ``distance`` from its midpoint, square to it."""
    distance = non_negative("influence_distance", distance)
    kin = robot.kinematics(np.zeros(robot.nq))
    length = float(np.linalg.norm(kin.b - kin.a, axis=1).max())  # segment lengths do not depend on q
    ends = np.zeros((1, 3)), np.array([[length, 0.0, 0.0]])
    jacobian = np.zeros((1, 3, 1))
    point = np.array([[0.5 * length, distance, 0.0]])
    return float(danger_field(params, *ends, jacobian, jacobian, np.zeros(1), point).sdf[0])


def repulsion(params: DangerFieldParams, kin: KinematicsResult, points: np.ndarray, sdf_threshold: float,
              gain: float = 1.0):
    """U_rep of eq 17 (times ``gain``, k_rep) and its gradient (n,) at the configuration of ``kin``."""
    if not len(points):
        return 0.0, np.zeros(kin.ja.shape[-1])
    field = field_of(params, kin, np.zeros(kin.ja.shape[-1]), points)
    excess = np.maximum(field.sdf - sdf_threshold, 0.0)
    return gain * float(excess @ excess), (2.0 * gain) * excess @ field.grad_sdf


def _threshold(robot: RobotModel, params: DangerFieldParams, sdf_threshold, influence_distance) -> float:
    """SDF_t given, or from the influence distance (given, or the robot spec's default)."""
    if sdf_threshold is not None:
        return positive("sdf_threshold", sdf_threshold)
    return influence_threshold(robot, params, paper_default(robot.name, "influence_distance", influence_distance))


class FirasController(Policy):
    """-grad(gamma U + U_rep)^T - K_D qd (+ g(q) on torque arms); acceleration reference otherwise.

    ``repulsion_gain`` is k_rep of eq 17; the threshold SDF_t is ``sdf_threshold`` if given, else
    :func:`influence_threshold` of ``influence_distance`` (m). Defaults: the robot spec's.
    :meth:`storage` adds U_rep.
    """

    name = "firas"
    uses_points = True

    def __init__(self, robot_model, danger_field_params, action_scale, control_mode, *, repulsion_gain=None,
                 influence_distance=None, sdf_threshold=None, **gains):
        super().__init__(robot_model, danger_field_params, action_scale, control_mode, **gains)
        self.repulsion_gain = non_negative("repulsion_gain", self.paper_default("repulsion_gain", repulsion_gain))
        self.sdf_threshold = _threshold(robot_model, danger_field_params, sdf_threshold, influence_distance)

    def _command(self, obs) -> np.ndarray:
        kin = self.robot.kinematics(obs["q"])
        _, grad_rep = repulsion(self.danger_field_params, kin, obs["points"], self.sdf_threshold, self.repulsion_gain)
        minus_grad = self.gamma * self._attractive(kin, obs["goal"]).minus_gradient - grad_rep
        return self._base_command(kin, obs, minus_grad)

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
    repulsion_gain: float | None = None,
    influence_distance: float | None = None,
    sdf_threshold: float | None = None,
    step: float = 1e-2,
    iterations: int = 6000,
    gradient_tol: float = 1e-9,
) -> FirasDescent:
    """Steepest descent on gamma U + U_rep (eq 17-18) from ``q0`` in configuration space.

    Each iteration tries ``q - h grad`` projected onto the joint limits and accepts it on
    Armijo's condition (then h grows by 1.5, up to 1), else halves h. Stops after
    ``iterations`` or when the gradient norm falls below ``gradient_tol``. ``gamma``, ``k_p``,
    ``k_o``, ``zeta``, ``repulsion_gain`` and the threshold (``sdf_threshold``, or from
    ``influence_distance``) default to the robot spec's, as in :class:`FirasController`.
    """
    goal = np.asarray(goal, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    q = np.asarray(q0, dtype=np.float64).copy()
    gamma, k_p, k_o, zeta = (positive(name, paper_default(robot.name, name, value))
                             for name, value in (("gamma", gamma), ("k_p", k_p), ("k_o", k_o), ("zeta", zeta)))
    gain = non_negative("repulsion_gain", paper_default(robot.name, "repulsion_gain", repulsion_gain))
    sdf_threshold = _threshold(robot, danger_field_params, sdf_threshold, influence_distance)
    positive("step", step)
    iterations = integer("iterations", iterations, 0)

    def evaluate(q):
        kin = robot.kinematics(q)
        att = attractive(kin, goal, k_p, k_o, zeta)
        rep, grad_rep = repulsion(danger_field_params, kin, points, sdf_threshold, gain)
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
