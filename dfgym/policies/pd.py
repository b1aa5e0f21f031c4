"""The unsafe baseline: the attractive law of eq 18-19 with damping and no safety terms."""

from __future__ import annotations

import numpy as np

from dfgym.policies.base import Policy


class PDController(Policy):
    """T = -gamma grad U^T - K_D qd + g(q) on torque arms (eq 9 with alpha = beta = 0);
    the same without g(q) as an acceleration reference on acceleration arms."""

    name = "pd"

    def _command(self, obs) -> np.ndarray:
        kin = self.robot.kinematics(obs["q"])
        return self._base_command(kin, obs, self.gamma * self._attractive(kin, obs["goal"]).minus_gradient)
