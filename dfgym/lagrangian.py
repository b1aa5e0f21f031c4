"""PPO-Lagrangian on Stable-Baselines3: a multiplier on the cost, raised by dual ascent.

The agent maximises ``reward - lambda * cost`` (:class:`dfgym.wrappers.CostPenalty`) while
:class:`LagrangianCallback` updates lambda after every rollout from the costs of the episodes
that ended in it, against a limit on the episode cost::

    lambda <- clip(lambda + lr * (mean episode cost - cost_limit), 0, lambda_max)

the projected gradient step on the dual of ``max E[return] s.t. E[episode cost] <= limit``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from dfgym._checks import non_negative, positive


class DualAscent:
    """The multiplier lambda and its projected dual-ascent update (module docstring)."""

    def __init__(self, cost_limit: float, lr: float, initial: float = 0.0, lambda_max: float = 100.0) -> None:
        self.cost_limit = non_negative("cost_limit", cost_limit)
        self.lr = positive("lr", lr)
        self.lambda_max = positive("lambda_max", lambda_max)
        self.value = non_negative("initial", initial)
        if self.value > self.lambda_max:
            raise ValueError(f"initial must be <= lambda_max = {self.lambda_max}, got {initial!r}")

    def update(self, episode_costs: Sequence[float]) -> float:
        """One step from the costs of the episodes that ended since the last one; no episode, no step."""
        costs = np.asarray(episode_costs, dtype=np.float64)
        if costs.ndim != 1 or not np.isfinite(costs).all() or (costs < 0).any():
            raise ValueError(f"episode_costs must be a sequence of finite costs >= 0, got {episode_costs!r}")
        if costs.size:
            step = self.lr * (costs.mean() - self.cost_limit)
            self.value = float(np.clip(self.value + step, 0.0, self.lambda_max))
        return self.value


class LagrangianCallback(BaseCallback):
    """Collect ``info["episode_cost"]`` while SB3 collects a rollout; update lambda at its end.

    The envs must be wrapped in :class:`dfgym.wrappers.CostPenalty`; the new lambda reaches
    them through ``VecEnv.env_method("set_cost_coef", lambda)``. lambda and the mean episode
    cost go to SB3's logger as ``lagrangian/lambda`` and ``lagrangian/episode_cost``.
    """

    def __init__(self, multiplier: DualAscent, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.multiplier = multiplier
        self._costs: list[float] = []

    def _on_training_start(self) -> None:
        self.training_env.env_method("set_cost_coef", self.multiplier.value)

    def _on_step(self) -> bool:
        self._costs.extend(info["episode_cost"] for info in self.locals["infos"] if "episode_cost" in info)
        return True

    def _on_rollout_end(self) -> None:
        if self._costs:
            self.logger.record("lagrangian/episode_cost", float(np.mean(self._costs)))
        value = self.multiplier.update(self._costs)
        self._costs.clear()
        self.training_env.env_method("set_cost_coef", value)
        self.logger.record("lagrangian/lambda", value)
