"""The passivity-based controller of eq 9 (torque arms) and eq 20 (acceleration arms)."""

from __future__ import annotations

import math

import numpy as np

from dfgym._checks import boolean, non_negative
from dfgym._field_kernel import field_arrays
from dfgym._jit import njit
from dfgym.gains import FieldGain
from dfgym.policies.attractive import attractive_into
from dfgym.policies.base import Policy, check_gain, damping_row, spec_default


def _gain(name: str, value) -> float | FieldGain:
    """A FieldGain as it is, otherwise a float >= 0 (ValueError naming ``name``)."""
    return value if isinstance(value, FieldGain) else non_negative(name, value)


class PassivityController(Policy):
    """Eq 9: T = -gamma grad U^T - alpha P(qd) grad SDF^T - K_D qd - beta dDF/dqd^T + g(q),
    with P(qd) = |qd|^2 I - qd qd^T; on acceleration arms eq 20, the same right-hand side as a
    joint-acceleration reference with J^T h_ext (wrist wrench) in place of g(q).

    grad SDF and dDF/dqd are summed over the points. ``alpha`` and ``beta`` are floats >= 0 or
    :class:`FieldGain` (section 6: ``alpha = FieldGain(0.5)`` is 0.5 SDF, ``beta`` 0.5 DDF).

    Discrete time, on acceleration arms (``control_dt`` given, as by ``from_env``): the env
    integrates the reference over control_dt, qd_ref <- qd_ref + dt T, which the joints track
    (the policy sees the measured qd: the forms below hold for qd_ref = qd, and where a command
    exceeds the action limits the env's clipping changes it). The steering term
    S = -alpha P(qd) grad SDF^T is workless (qd^T S = 0), but one explicit step of it lengthens
    qd (by dt^2 |S|^2 in |qd|^2), which next to the human grows into kN contacts at small eps;
    it is applied as the rotation of qd through theta = dt |S| / |qd| (at most a quarter turn)
    towards S, which keeps |qd|: S sin(theta)/(dt |S| / |qd|) - qd (1 - cos theta)/dt. The dissipative
    terms D = -K_D qd - beta dDF/dqd^T (qd^T D <= 0, Theorem 3.1) are scaled down where one step
    would take |qd| past its minimum along D (overshoot): by min(1, max(0, -qd^T D) / (dt |D|^2)).
    Torque arms keep the continuous-time law (PyBullet integrates the full dynamics there;
    see the README's "Not done yet"). An eps below the robot spec's ``min_eps`` (the smallest
    measured stable: planar 1e-3, IRB-140 0.1, Panda 2.0) is refused (ValueError naming eps), and
    so are alpha and beta above the spec's ``max_gains`` (:func:`~dfgym.policies.base.check_gain`);
    ``allow_unstable=True`` skips both checks (to study the loop outside its stable range).
    """

    name = "passivity"
    uses_points = True
    uses_wrench = True

    def __init__(self, robot_model, danger_field_params, action_scale, control_mode, *, alpha=None, beta=None,
                 allow_unstable: bool = False, **gains):
        super().__init__(robot_model, danger_field_params, action_scale, control_mode, **gains)
        self.alpha = _gain("alpha", self.paper_default("alpha", alpha))
        self.beta = _gain("beta", self.paper_default("beta", beta))
        if boolean("allow_unstable", allow_unstable):
            return
        for name in ("alpha", "beta"):
            check_gain(self.robot.name, self.name, name, getattr(self, name))
        least = spec_default(self.robot.name, "min_eps")
        if least is not None and danger_field_params.eps < least:
            raise ValueError(f"eps = {danger_field_params.eps}: below {least}, the smallest eps at which the passivity "
                             f"controller on {self.robot.name!r} was measured stable (docs/measurements.md; below it, it "
                             f"saturates its commands or runs into kN contacts); pass a larger eps")

    def _command(self, obs) -> np.ndarray:
        kin = self.robot.kinematics(obs["q"])
        out = self._compensation(kin, obs)
        p = self.danger_field_params
        held = self.control_dt is not None and self.control_mode != "torque"
        _add_passivity_law(kin.a, kin.b, kin.ja, kin.jb, kin.ee_position, kin.ee_rotation, kin.ee_jacobian,
                           obs["goal"], obs["qd"], obs["points"], self.k_d, self.gamma, self.k_p, self.k_o, self.zeta,
                           p.eps, p.lambda1, p.lambda2, p.lambda3, *_factor(self.alpha), *_factor(self.beta),
                           self.control_dt if held else 0.0, out)
        return out


def _factor(gain) -> tuple[float, bool]:
    """(value, whether it multiplies the field) of a float or FieldGain."""
    return (gain.factor, True) if isinstance(gain, FieldGain) else (gain, False)


@njit
def _add_passivity_law(a, b, ja, jb, position, rotation, jac, goal, qd, points, k_d, gamma, k_p, k_o, zeta,
                       eps, lam1, lam2, lam3, alpha, alpha_per_sdf, beta, beta_per_ddf, dt, out) -> None:
    """out += the right-hand side of eq 9 / eq 20 but its compensation term (which ``out``
    holds): gamma (-grad U)^T (eq 19, at the end-effector pose and Jacobian ``jac``), then
    the steering S and the dissipation D = -K_D qd - beta dDF/dqd^T of the wire model (a, b,
    ja, jb) at ``points`` (:func:`_add_safety_terms`); S + D as they are for ``dt`` = 0
    (continuous time, torque arms), else held over dt (:func:`_add_held`)."""
    n = qd.shape[0]
    minus_gradient, e_p = np.empty(n), np.empty(min(goal.shape[0], 3))
    attractive_into(position, rotation, jac, goal, k_p, k_o, zeta, minus_gradient, e_p)
    steer, dissipation = np.zeros(n), np.empty(n)
    for i in range(n):
        out[i] += gamma * minus_gradient[i]
        dissipation[i] = -damping_row(k_d, qd, i)
    if points.shape[0]:
        _add_safety_terms(eps, lam1, lam2, lam3, a, b, ja, jb, qd, points, alpha, alpha_per_sdf, beta, beta_per_ddf,
                          steer, dissipation)
    if dt > 0.0:
        _add_held(qd, steer, dissipation, dt, out)
    else:
        for i in range(n):
            out[i] = out[i] + steer[i] + dissipation[i]


@njit
def _add_safety_terms(eps, lam1, lam2, lam3, a, b, ja, jb, qd, points,
                      alpha, alpha_per_sdf, beta, beta_per_ddf, steer, dissipation) -> None:
    """steer += -alpha P(qd) grad SDF^T, dissipation += -beta dDF/dqd^T (eq 9, eq 20), with
    P(qd) = |qd|^2 I - qd qd^T, the danger field (eq 1-5) of the wire model (a, b, ja, jb) at
    ``points``, its gradients summed over the points; alpha (beta) is multiplied by the total
    SDF (DDF) where ``alpha_per_sdf`` (``beta_per_ddf``): section 6's alpha = 0.5 SDF, beta = 0.5 DDF."""
    m, n = points.shape[0], qd.shape[0]
    total, sdf, ddf, grad_sdf, ddf_dqd = field_arrays(eps, lam1, lam2, lam3, a, b, ja, jb, qd, points)
    if not math.isfinite(total):  # a non-finite input: a non-finite command, which Policy.command names
        steer[:] = np.nan
        return
    if alpha_per_sdf:
        alpha *= sdf.sum()
    if beta_per_ddf:
        beta *= ddf.sum()
    qd2, qd_grad = 0.0, 0.0
    grad = np.zeros(n)
    for i in range(n):
        for j in range(m):
            grad[i] += grad_sdf[j, i]
        qd2 += qd[i] * qd[i]
        qd_grad += qd[i] * grad[i]
    for i in range(n):
        total = 0.0
        for j in range(m):
            total += ddf_dqd[j, i]
        steer[i] -= alpha * (qd2 * grad[i] - qd_grad * qd[i])
        dissipation[i] -= beta * total


@njit
def _add_held(qd, steer, dissipation, dt, out) -> None:
    """out += the steering term as a rotation of qd and the dissipative terms capped against
    overshoot, for an acceleration reference held over ``dt`` (class docstring)."""
    n = qd.shape[0]
    speed2, steer2, diss2, power = 0.0, 0.0, 0.0, 0.0  # |qd|^2, |S|^2, |D|^2, qd^T D
    for i in range(n):
        speed2 += qd[i] * qd[i]
        steer2 += steer[i] * steer[i]
        diss2 += dissipation[i] * dissipation[i]
        power += qd[i] * dissipation[i]
    if speed2 > 0.0 and steer2 > 0.0:
        full = dt * np.sqrt(steer2 / speed2)  # the angle S asks for
        theta = min(full, 0.5 * np.pi)
        along, back = np.sin(theta) / full, (1.0 - np.cos(theta)) / dt
        for i in range(n):
            out[i] += along * steer[i] - back * qd[i]
    scale = 1.0
    if dt * diss2 > -power:
        scale = max(-power, 0.0) / (dt * diss2)
    for i in range(n):
        out[i] += scale * dissipation[i]
