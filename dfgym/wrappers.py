"""Wrappers for libraries that expect other step signatures."""

from __future__ import annotations

import gymnasium as gym


class SafetyStep(gym.Wrapper):
    """Return the 6-tuple ``(obs, reward, cost, terminated, truncated, info)`` of safe-RL libraries.

    ``cost`` is ``info["cost"]`` (the danger-field cost); the info dict is left as it is.
    """

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, info["cost"], terminated, truncated, info
