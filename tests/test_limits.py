"""Limits that bind: extreme actions held until the clipping in the envs actually acts.

- IRB-140 (Fig. 4): a unit acceleration reference (40 rad/s^2) held on three joints drives the
  integrated velocity reference to the joint speed limits and then the position reference to
  the joint position limits. The limits are the ABB data sheet's (REFERENCE.md), written here,
  and the model's (URDF through Pinocchio) must equal them.
- Planar arm: an action beyond [-1, 1] is clipped to the joint effort limits (50 N m). The
  torque that acted is recovered from PyBullet's motion against eq 8 integrated with
  Pinocchio's B and h, not read back from the env.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import dfgym  # noqa: F401  (registers the ids)
from dfgym.planar_scenarios import PlanarScenario

# ABB IRB-140 product specification (REFERENCE.md): joint ranges (rad) and speeds (rad/s)
DATA_SHEET_LOWER = np.array([-3.1416, -1.5708, -4.0143, -3.4907, -2.0071, -6.9813])
DATA_SHEET_UPPER = np.array([3.1416, 1.9199, 0.8727, 3.4907, 2.0071, 6.9813])
DATA_SHEET_SPEED = np.array([3.4907, 3.4907, 4.5379, 6.2832, 6.2832, 7.854])
ABSENT = dict(human_script="static", human_params={"position": (1.2, -3.5), "heading": math.pi / 2})
# joints 1, 4, 6 (base turn and the two wrist rolls) keep the tool above the table while they
# sweep their whole range from the cycle's start pose; -1 on joint 4 tests the lower limits
ACTION = np.array([1.0, 0.0, 0.0, -1.0, 0.0, 1.0])
DRIVEN = np.flatnonzero(ACTION)


@pytest.fixture(scope="module")
def saturated_run():
    env = gym.make("dfgym/IRB140Cycle-v1", **ABSENT)
    env.reset(seed=0)
    base = env.unwrapped
    rows = {k: [] for k in ("q_ref", "qd_ref", "q", "qd", "force")}
    for _ in range(500):  # 2 s: joint 6 needs 0.2 s to reach 7.85 rad/s, then 0.85 s to 6.98 rad
        obs, _, terminated, truncated, info = env.step(ACTION)
        assert not (terminated or truncated)
        for key, value in (("q_ref", base.arm.q_ref.copy()), ("qd_ref", base.arm.qd_ref.copy()), ("q", obs["q"]),
                           ("qd", obs["qd"]), ("force", info["contact_force"])):
            rows[key].append(value)
    model = base.robot_model
    env.close()
    return {k: np.array(v) for k, v in rows.items()} | {"model": model, "dt": base.control_dt,
                                                        "scale": base.action_scale}


def test_model_limits_are_the_data_sheets(saturated_run):
    model = saturated_run["model"]
    np.testing.assert_array_equal(model.q_lower, DATA_SHEET_LOWER)
    np.testing.assert_array_equal(model.q_upper, DATA_SHEET_UPPER)
    np.testing.assert_array_equal(model.qd_max, DATA_SHEET_SPEED)


def test_speed_reference_saturates_at_the_speed_limit(saturated_run):
    run = saturated_run
    qd_ref, dt, scale = run["qd_ref"][:, DRIVEN], run["dt"], run["scale"][DRIVEN]
    limit, sign = DATA_SHEET_SPEED[DRIVEN], ACTION[DRIVEN]
    assert not run["force"].any()  # free motion: nothing but the limits stops the joints
    assert (np.abs(run["qd_ref"]) <= DATA_SHEET_SPEED).all()
    # before saturating, qd_ref grows by a dt per step; it saturates after ceil(qd_max / (a dt)) steps
    ramp = np.ceil(limit / (scale * dt)).astype(int)
    for j in range(len(DRIVEN)):
        k = ramp[j]
        np.testing.assert_allclose(qd_ref[: k - 1, j], sign[j] * scale[j] * dt * np.arange(1, k), rtol=1e-12)
        assert qd_ref[k - 1, j] == sign[j] * limit[j]  # exactly the limit: the clip bound, not overshoot
        moving = np.abs(run["q_ref"][:, DRIVEN[j]] - (DATA_SHEET_UPPER if sign[j] > 0 else DATA_SHEET_LOWER)[DRIVEN[j]]) > 0
        held = np.arange(len(qd_ref)) >= k - 1
        assert (qd_ref[held & moving, j] == sign[j] * limit[j]).sum() > 10  # it stays there a while
    # the undriven joints' references do not move
    np.testing.assert_array_equal(run["qd_ref"][:, ACTION == 0], 0.0)


def test_position_reference_saturates_at_the_joint_limits(saturated_run):
    run = saturated_run
    q_ref = run["q_ref"]
    assert (q_ref >= DATA_SHEET_LOWER).all() and (q_ref <= DATA_SHEET_UPPER).all()
    target = np.where(ACTION > 0, DATA_SHEET_UPPER, DATA_SHEET_LOWER)
    for j in DRIVEN:
        reached = np.flatnonzero(q_ref[:, j] == target[j])
        assert reached.size, f"joint {j + 1} never reached its limit"
        k = reached[0]
        assert (q_ref[k:, j] == target[j]).all()  # and is held there
        assert (run["qd_ref"][k:, j] == 0.0).all()  # with the speed reference zeroed at the limit
    # the joints follow (position loop): at the end they sit at the limit
    np.testing.assert_allclose(run["q"][-1, DRIVEN], target[DRIVEN], atol=1e-3)


def test_measured_speed_reaches_the_limit(saturated_run):
    """The limit binds on the simulated joints too. PyBullet's position loop overshoots the
    clipped speed reference while it catches up the lag built up during the ramp: measured 4.2 %
    (joint 1) with the loop gains 0.5 / 1.0 of SimArm; allowed 10 %."""
    ratio = np.abs(saturated_run["qd"][:, DRIVEN]).max(axis=0) / DATA_SHEET_SPEED[DRIVEN]
    print(f"peak measured |qd| / qd_max on joints {DRIVEN + 1}: {np.round(ratio, 4)}")
    assert (ratio > 0.95).all()
    assert (ratio < 1.10).all()


# ------------------------------------------------------------------------------ planar
FAR = PlanarScenario(start_q=(0.3, 0.8), goal=(1.0, 1.0), obstacles=((-3.0, -3.0, 0.1),))
EFFORT = 50.0  # N m, the planar arm's joint effort limit (PlanarReach-v1 docstring, URDF)


@pytest.mark.parametrize("action", [(3.0, -7.0), (-1.5, 2.0), (10.0, 10.0)])
def test_planar_torque_is_clipped_to_the_effort_limit(action):
    env = gym.make("dfgym/PlanarReach-v1", scenario=FAR, perturb=False)
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    robot, h = base.robot_model, base.physics_dt
    assert np.array_equal(robot.effort_max, [EFFORT, EFFORT])
    q0 = obs["q"].copy()
    obs, _, _, _, info = env.step(np.array(action))
    env.close()
    assert info["action_clipped"] == 2
    # two semi-implicit Euler substeps of eq 8 from rest under the clipped torque
    tau = np.sign(action) * EFFORT
    q, qd = q0.copy(), np.zeros(2)
    for _ in range(base.substeps):
        qd = qd + h * np.linalg.solve(robot.mass_matrix(q), tau - robot.coriolis(q, qd) @ qd - robot.gravity(q))
        q = q + h * qd
    np.testing.assert_allclose(obs["qd"], qd, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(obs["q"], q, rtol=0, atol=1e-12)
    # and not the unclipped torque (which would move the arm |action| times as fast)
    unclipped = h * base.substeps * np.linalg.solve(robot.mass_matrix(q0), np.array(action) * EFFORT)
    assert np.linalg.norm(obs["qd"] - unclipped) > 0.1 * np.linalg.norm(unclipped)
