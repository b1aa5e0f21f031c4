"""The ids of dfgym's environments and their registration with Gymnasium.

Entry points are strings, so registering imports neither PyBullet nor the environments.
"""

from __future__ import annotations

import gymnasium as gym

# name -> (entry point, keyword arguments, max_episode_steps). Time limits from the passivity
# controller's measured convergence (4 ms steps): planar nominal and perturbed seeds reach the
# 2 cm tolerance in 47-51 s (60 s allowed); IRB140Reach seeds 0-7 take 2.6-32 s (40 s);
# IRB140Cycle's eight legs take 34-55 s (60 s).
_SPECS = {
    "PlanarReach-v0": ("dfgym.envs.planar:PlanarEnv", {}, 15000),
    "PlanarMoving-v0": ("dfgym.envs.planar:PlanarEnv", {"moving": True}, 15000),
    "IRB140Reach-v0": ("dfgym.envs.irb140:IRB140Env", {"task": "reach"}, 10000),
    "IRB140Cycle-v0": ("dfgym.envs.irb140:IRB140Env", {"task": "cycle"}, 15000),
}

ENV_IDS = tuple(f"dfgym/{name}" for name in _SPECS)
"""Every registered environment id."""


def register_envs() -> None:
    """Register every id in :data:`ENV_IDS` with Gymnasium (idempotent)."""
    for name, (entry_point, kwargs, max_steps) in _SPECS.items():
        env_id = f"dfgym/{name}"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=entry_point, kwargs=kwargs, max_episode_steps=max_steps)
