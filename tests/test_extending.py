"""docs/extending.md, done as it says: a toy robot, a toy human script, their envs."""

from __future__ import annotations

import math
import shutil

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from dfgym._assets import asset_path
from dfgym._jit import njit
from dfgym.envs import DangerFieldEnv
from dfgym.evaluation import EpisodeTask, run_episode
from dfgym.policies import make_policy
from dfgym.policy_specs import PolicySpec
from dfgym.robots import ROBOTS, RobotSpec, register_robot
from dfgym.sim import human_scripts
from dfgym.sim.skeleton import POSE_SIZE, standing_pose


@pytest.fixture(scope="module")
def toy_robot(tmp_path_factory):
    """A two-link arm from a URDF outside the package, with no controller defaults."""
    urdf = tmp_path_factory.mktemp("toy") / "toy_arm.urdf"
    shutil.copy(asset_path("planar_2dof.urdf"), urdf)
    spec = RobotSpec(name="toy_arm", urdf=str(urdf), ee_frame="tool", control_mode="torque",
                     physics_dt=0.002, substeps=2, home=(0.0, 0.0), eps=0.1)
    register_robot(spec)
    if "dfgym-test/ToyReach-v1" not in gym.registry:
        gym.register("dfgym-test/ToyReach-v1", entry_point="dfgym.envs.core:DangerFieldEnv", max_episode_steps=100,
                     kwargs=dict(robot="toy_arm", cell="posts", task="reach_point"))
    yield spec
    ROBOTS.pop("toy_arm")


def test_a_toy_robot_is_one_spec_and_one_registration(toy_robot):
    env = gym.make("dfgym-test/ToyReach-v1")
    check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.contract.robot is toy_robot
    np.testing.assert_array_equal(env.unwrapped.action_scale, env.unwrapped.robot_model.effort_max)
    # no controller defaults: the controllers say which gain is missing ...
    with pytest.raises(ValueError, match="gamma"):
        make_policy("passivity", env)
    policy = make_policy("pd", env, gamma=10.0, k_d=10.0, k_p=1.0, k_o=1.0, zeta=1.0)
    obs, _ = env.reset(seed=0)
    assert np.isfinite(policy.command(obs)).all()
    env.close()
    # ... and the evaluation runs the random policy without a storage function (V not recorded)
    result = run_episode(EpisodeTask("dfgym-test/ToyReach-v1", PolicySpec("random"), seed=0, max_steps=50))
    assert math.isnan(result.metrics["max_storage_increase"])
    assert np.isfinite(result.metrics["danger_field_integral"])


def test_a_robot_name_cannot_be_registered_twice(toy_robot):
    from dataclasses import replace

    with pytest.raises(ValueError, match="toy_arm"):
        register_robot(replace(toy_robot, eps=0.2))
    with pytest.raises(ValueError, match="unknown robot 'no_arm'"):
        DangerFieldEnv("no_arm", "posts", "reach_point")


@njit
def _sway(t, p, out):
    """Standing at (p[0], p[1]) facing p[2], swaying the torso at p[3] rad/s."""
    for i in range(POSE_SIZE):
        out[0, i] = 0.0
        out[1, i] = 0.0
    out[0, 0], out[0, 1], out[0, 2] = p[0], p[1], p[2]
    out[0, 3] = 0.2 * math.sin(p[3] * t)
    out[1, 3] = 0.2 * p[3] * math.cos(p[3] * t)


class Sway(human_scripts.Script):
    """A toy script: one file, one register_script call."""

    def __init__(self, position=(1.2, -0.1), rate: float = 2.0) -> None:
        self._params = np.array([*standing_pose(*position)[:2], math.pi, float(rate)])

    _kernel = staticmethod(_sway)


def test_a_toy_human_script_is_one_class_and_one_registration():
    human_scripts.register_script("sway", Sway)
    try:
        env = gym.make("dfgym/IRB140Reach-v1", human_script="sway", human_params={"rate": 3.0})
        obs, _ = env.reset(seed=0)
        torso = []
        for _ in range(100):
            obs, *_ = env.step(np.zeros(6, dtype=np.float32))
            torso.append(obs["points"][4].copy())  # POINT_NAMES: the torso is the fifth
        assert np.ptp(np.array(torso)[:, 0]) > 0.01  # it sways
        env.close()
        with pytest.raises(ValueError, match="another script"):
            human_scripts.register_script("sway", human_scripts.Static)
    finally:
        human_scripts.SCRIPTS.pop("sway")


@pytest.mark.parametrize("robot, cell, task, message", [
    ("franka_panda", "posts", "reach_point", "2-joint arm"),
    ("irb140", "human", "reach_point", "works in a PostsCell"),
    ("planar2dof", "posts", "cycle", "works in a HumanCell"),
    ("planar2dof", "box", "reach_point", "unknown cell 'box'"),
    ("planar2dof", "posts", "dance", "unknown task 'dance'"),
])
def test_parts_that_do_not_fit_are_refused_by_name(robot, cell, task, message):
    with pytest.raises(ValueError, match=message):
        DangerFieldEnv(robot, cell, task)


def test_an_acceleration_robot_needs_its_scale_and_sensor():
    with pytest.raises(ValueError, match="action_scale .* and sensor_link"):
        RobotSpec(name="bad", urdf="irb140.urdf", ee_frame="tool0", control_mode="acceleration",
                  physics_dt=0.004, substeps=1, home=(0.0,) * 6, eps=1.0)


def test_an_infeasible_reach_region_is_an_error_not_a_hang():
    from dataclasses import replace

    from dfgym.robots import robot_spec

    irb = robot_spec("irb140")
    region = replace(irb.human_cell.reach, height=(2.0, 3.0))  # out of reach
    spec = replace(irb, name="irb140_high", human_cell=replace(irb.human_cell, reach=region))
    register_robot(spec)
    try:
        env = DangerFieldEnv("irb140_high", "human", "reach_pose")
        with pytest.raises(ValueError, match="reach region"):
            env.reset(seed=0)
        env.close()
    finally:
        ROBOTS.pop("irb140_high")
