"""The unsafe baseline: the attractive law of eq 18-19 with damping and no safety terms."""

from __future__ import annotations

import numpy as np

from dfgym.policies.base import Policy, add_attractive_damping


class PDController(Policy):
    """T = -gamma grad U^T - K_D qd + g(q) on torque arms (eq 9 with alpha = beta = 0);
    the same without g(q) as an acceleration reference on acceleration arms."""

    name = "pd"

    def _command(self, obs) -> np.ndarray:
        kin = self.robot.kinematics(obs["q"])
        out = self._compensation(kin, obs)
        add_attractive_damping(kin.ee_position, kin.ee_rotation, kin.ee_jacobian, obs["goal"], obs["qd"], self.k_d,
                               self.gamma, self.k_p, self.k_o, self.zeta, np.zeros(self.n), out)
        return out
