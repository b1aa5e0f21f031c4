"""The FIRAS artificial-potential baseline of eq 17, as a controller and as a planner (Fig. 3).

    U_rep(q) = sum_j (SDF_j - SDF_t)^2 over the points with SDF_j >= SDF_t          (eq 17)

added to the attractive gamma U of eq 18; the controller applies -grad(gamma U + U_rep)^T - K_D qd
(+ g(q) on torque arms), and :func:`firas_descent` runs steepest descent on the same potential
in configuration space.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dfgym._checks import integer, positive
from dfgym.danger_field import DangerFieldParams, field_of
from dfgym.models import KinematicsResult, RobotModel
from dfgym.planar_scenarios import FIRAS_SDF_THRESHOLD
from dfgym.policies.attractive import attractive
from dfgym.policies.base import Policy, paper_default


def repulsion(params: DangerFieldParams, kin: KinematicsResult, points: np.ndarray, sdf_threshold: float):
    """U_rep of eq 17 and its gradient (n,) at the configuration of ``kin``."""
    if not len(points):
        return 0.0, np.zeros(kin.ja.shape[-1])
    field = field_of(params, kin, np.zeros(kin.ja.shape[-1]), points)
    excess = np.maximum(field.sdf - sdf_threshold, 0.0)
    return float(excess @ excess), 2.0 * excess @ field.grad_sdf


class FirasController(Policy):
    """-grad(gamma U + U_rep)^T - K_D qd (+ g(q) on torque arms); acceleration reference otherwise.

    ``sdf_threshold`` is SDF_t of eq 17 (default 5, section 4). :meth:`storage` adds U_rep.
    """

    name = "firas"
    uses_points = True

    def __init__(self, robot_model, danger_field_params, action_scale, control_mode, *,
                 sdf_threshold: float = FIRAS_SDF_THRESHOLD, **gains):
        super().__init__(robot_model, danger_field_params, action_scale, control_mode, **gains)
        self.sdf_threshold = positive("sdf_threshold", sdf_threshold)

    def _command(self, obs) -> np.ndarray:
        kin = self.robot.kinematics(obs["q"])
        _, grad_rep = repulsion(self.danger_field_params, kin, obs["points"], self.sdf_threshold)
        minus_grad = self.gamma * self._attractive(kin, obs["goal"]).minus_gradient - grad_rep
        return self._base_command(kin, obs, minus_grad)

    def _extra_potential(self, kin: KinematicsResult, obs) -> float:
        return repulsion(self.danger_field_params, kin, obs["points"], self.sdf_threshold)[0]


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
    positive("sdf_threshold", sdf_threshold)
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
