"""The passivity-based controller of eq 9 (torque arms) and eq 20 (acceleration arms)."""

from __future__ import annotations

import numpy as np

from dfgym._checks import non_negative
from dfgym.danger_field import field_of
from dfgym.policies.base import FieldGain, Policy


def _gain(name: str, value) -> float | FieldGain:
    """A FieldGain as it is, otherwise a float >= 0 (ValueError naming ``name``)."""
    return value if isinstance(value, FieldGain) else non_negative(name, value)


class PassivityController(Policy):
    """Eq 9: T = -gamma grad U^T - alpha P(qd) grad SDF^T - K_D qd - beta dDF/dqd^T + g(q),
    with P(qd) = |qd|^2 I - qd qd^T; on acceleration arms eq 20, the same right-hand side as a
    joint-acceleration reference with J^T h_ext (wrist wrench) in place of g(q).

    grad SDF and dDF/dqd are summed over the points. ``alpha`` and ``beta`` are floats >= 0 or
    :class:`FieldGain` (section 6: ``alpha = FieldGain(0.5)`` is 0.5 SDF, ``beta`` 0.5 DDF).
    """

    name = "passivity"
    uses_points = True
    uses_wrench = True

    def __init__(self, robot_model, danger_field_params, action_scale, control_mode, *, alpha=None, beta=None, **gains):
        super().__init__(robot_model, danger_field_params, action_scale, control_mode, **gains)
        self.alpha = _gain("alpha", self.paper_default("alpha", alpha))
        self.beta = _gain("beta", self.paper_default("beta", beta))

    def _command(self, obs) -> np.ndarray:
        q, qd, points = obs["q"], obs["qd"], obs["points"]
        kin = self.robot.kinematics(q)
        out = self._base_command(kin, obs, self.gamma * self._attractive(kin, obs["goal"]).minus_gradient)
        if len(points):
            field = field_of(self.danger_field_params, kin, qd, points)
            ones = np.ones(len(points))  # sums over the points as products (faster on small arrays)
            grad_sdf = ones @ field.grad_sdf
            alpha = self.alpha.factor * (ones @ field.sdf) if isinstance(self.alpha, FieldGain) else self.alpha
            beta = self.beta.factor * (ones @ field.ddf) if isinstance(self.beta, FieldGain) else self.beta
            out -= alpha * ((qd @ qd) * grad_sdf - (qd @ grad_sdf) * qd)  # alpha P(qd) grad SDF^T
            out -= beta * (ones @ field.ddf_dqd)
        return out
