"""The ids of dfgym's environments and their registration with Gymnasium.

Every id is a combination of a robot (:mod:`dfgym.robots`), a cell (:mod:`dfgym.cells`) and a
task (:mod:`dfgym.tasks`) made by :class:`dfgym.envs.DangerFieldEnv`. Entry points are strings,
so registering imports neither PyBullet nor the environments.
"""

from __future__ import annotations

import gymnasium as gym

ENTRY_POINT = "dfgym.envs.core:DangerFieldEnv"

# name -> (robot, cell, task, other keyword arguments, max_episode_steps). Time limits from the
# passivity controller's measured convergence (4 ms steps): planar nominal and perturbed seeds
# reach the 2 cm tolerance in 47-51 s (60 s allowed); IRB140Reach seeds 0-7 take 2.9-41.6 s at
# eps 0.5 (60 s; 2.6-32 s at eps 1); IRB140Cycle's eight legs take 34-55 s (60 s). The Panda (1 ms
# steps): FrankaReach seeds 0-4 take 3.6-9.6 s (40 s), FrankaCycle's legs 47.6 s (60 s).
COMBINATIONS = {
    "PlanarReach-v1": ("planar2dof", "posts", "reach_point", {}, 15000),
    "PlanarMoving-v1": ("planar2dof", "posts", "reach_point", {"moving": True}, 15000),
    "PlanarRandom-v1": ("planar2dof", "posts", "reach_point", {"bank": "train"}, 15000),
    "IRB140Reach-v1": ("irb140", "human", "reach_pose", {}, 15000),
    "IRB140Cycle-v1": ("irb140", "human", "cycle", {}, 15000),
    "FrankaReach-v1": ("franka_panda", "human", "reach_pose", {}, 40000),
    "FrankaCycle-v1": ("franka_panda", "human", "cycle", {}, 60000),
}

ENV_IDS = tuple(f"dfgym/{name}" for name in COMBINATIONS)
"""Every registered environment id."""


def register_envs() -> None:
    """Register every id in :data:`ENV_IDS` with Gymnasium (idempotent)."""
    for name, (robot, cell, task, kwargs, max_steps) in COMBINATIONS.items():
        env_id = f"dfgym/{name}"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=ENTRY_POINT, max_episode_steps=max_steps,
                         kwargs=dict(robot=robot, cell=cell, task=task, **kwargs))
