"""Run every compiled kernel once (compiling it, or loading it from numba's cache)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import dfgym
from dfgym.danger_field import DangerFieldParams, danger_field
from dfgym.envs.core import WRENCH_RANGE
from dfgym.models import load_robot
from dfgym.policies import POLICY_NAMES, make_policy
from dfgym.sim.arm import _add_contact_torques, _add_contact_wrench


def run_every_kernel(steps: int) -> None:
    """``steps`` steps of every env under each built-in controller (and its storage function
    V), one batched field, and the contact kernels (wrist sensor, contact torque) on a contact
    row of the types PyBullet's contacts give."""
    for env_id in dfgym.ENV_IDS:
        env = gym.make(env_id)
        for name in POLICY_NAMES:
            obs, _ = env.reset(seed=0)
            policy = make_policy(name, env)
            for _ in range(steps):
                obs = env.step(policy.predict(obs)[0])[0]
            policy.storage(obs)
        env.close()
    robot = load_robot("planar2dof")
    kin = [robot.kinematics(q) for q in np.random.default_rng(0).uniform(-1, 1, (4, 2))]
    stacked = [np.stack([getattr(k, n) for k in kin]) for n in ("a", "b", "ja", "jb")]
    danger_field(DangerFieldParams(eps=0.1), *stacked, np.ones((4, 2)), np.ones((3, 3)))
    row = np.zeros((1, 16))
    _add_contact_wrench(row, np.zeros(3), WRENCH_RANGE, np.zeros(6))
    _add_contact_torques(kin[0].joint_jacobians, row, np.zeros(2))
