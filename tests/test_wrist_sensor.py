"""The IRB-140's wrist force/torque sensor against a known load, and inequality (13) on that episode.

The arm holds a pose with the tool pointing up; a box of known mass is put on top of the tool,
where PyBullet's own collision geometry of the tool-side links says the top is (getAABB at run
time: the shapes may change). Once the box rests, statics says what the sensor must read:
the load pushes on the tool with F = (0, 0, -m g) and, about the flange origin,
tau = (c - o) x F with c the box's centre of mass and o the flange (Pinocchio's forward
kinematics of the joint reading). Without contact the reading is exactly zero.

On the same episode the passivity slack of (13) is recomputed by hand: V = gamma U + 1/2 |qd|^2
(Remark 4, B = I) with U of eq 18 from scipy's quaternions, the port power qd^T J^T h from
PyBullet's Jacobian of the flange link, and the max over t0 <= t by a double loop.
"""

import math

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

import dfgym  # noqa: F401  (registers the ids)
from dfgym.metrics import passivity_slack
from dfgym.policies import PassivityController
from dfgym.recorder import EpisodeRecorder
from dfgym.sim.world import GRAVITY

ABSENT = dict(human_script="static", human_params={"position": (1.2, -3.5), "heading": math.pi / 2})
# zero pose (upper arm vertical, forearm horizontal) with joint 5 at -pi/2: the tool axis points up
TOOL_UP = np.array([0.0, 0.0, 0.0, 0.0, -math.pi / 2, 0.0])
MASS = 1.5  # kg
HALF = (0.02, 0.02, 0.01)  # box half extents (m): the load's own shape, not the robot's
SETTLE = 300  # 1.2 s for the box to come to rest on the tool
MEASURE = 50


def _flange(model, q):
    """Flange origin (world) from Pinocchio: the placement of joint 6 (tool0 has the same origin)."""
    import pinocchio as pin

    data = model.model.createData()
    pin.forwardKinematics(model.model, data, q)
    return np.array(data.oMi[model.nq].translation)


def _top_of_tool(base):
    """Centre (x, y) and top z of the union of the sensor-side links' AABBs."""
    cid, body = base.world.id, base.arm.body
    boxes = [p.getAABB(body, link, physicsClientId=cid) for link in sorted(base._sensor_links)]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return 0.5 * (lo[:2] + hi[:2]), hi[2], hi[:2] - lo[:2]


def _load_run(offset_fraction: float, push=(0.0, 0.0, 0.0)):
    env = gym.make("dfgym/IRB140Cycle-v0", **ABSENT)
    obs, info = env.reset(seed=0)
    base = env.unwrapped
    cid = base.world.id
    base.arm.reset(TOOL_UP, np.zeros(6))
    base._q_ref, base._qd_ref = TOOL_UP.copy(), np.zeros(6)
    hold = np.zeros(6)
    obs, _, _, _, info = env.step(hold)
    policy = PassivityController.from_env(env)
    recorder = EpisodeRecorder(env, policy.storage)
    recorder.reset(obs, info)
    states = [obs]
    free = []
    for _ in range(20):  # no load yet
        obs, _, _, _, info = env.step(hold)
        recorder.step(obs, info, 0.0)
        states.append(obs)
        free.append(obs["wrench"].copy())
    centre, top, extent = _top_of_tool(base)
    # off the axis by a fraction of the top's half width, so the torque is not zero
    position = [centre[0] + offset_fraction * 0.5 * extent[0], centre[1], top + HALF[2] + 1e-3]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=HALF, physicsClientId=cid)
    load = p.createMultiBody(MASS, shape, basePosition=position, physicsClientId=cid)
    p.changeDynamics(load, -1, lateralFriction=1.0, physicsClientId=cid)
    rows = []
    for _ in range(SETTLE + MEASURE):
        # a known horizontal push on the box (below friction's limit): the tool then holds it too
        com, _ = p.getBasePositionAndOrientation(load, physicsClientId=cid)
        p.applyExternalForce(load, -1, list(push), com, p.WORLD_FRAME, physicsClientId=cid)
        obs, _, _, _, info = env.step(hold)
        recorder.step(obs, info, 0.0)
        states.append(obs)
        com, _ = p.getBasePositionAndOrientation(load, physicsClientId=cid)
        velocity, _ = p.getBaseVelocity(load, physicsClientId=cid)
        others = [c[2] for c in p.getContactPoints(bodyA=load, physicsClientId=cid)]
        links = [c[4] for c in p.getContactPoints(bodyA=load, physicsClientId=cid)]
        rows.append(dict(wrench=obs["wrench"].copy(), com=np.array(com), speed=np.linalg.norm(velocity),
                         q=obs["q"].copy(), qd=obs["qd"].copy(), others=others, links=links))
    record = recorder.record()
    result = dict(free=np.array(free), rows=rows[SETTLE:], record=record, states=states, base=base,
                  policy=policy, offset=position[0] - centre[0], push=np.array(push))
    return env, result


@pytest.fixture(scope="module", params=[(0.0,), (0.4,), (0.0, (2.0, -1.5, 0.0))],
                ids=["on-axis", "off-axis", "pushed"])
def load_run(request):
    env, result = _load_run(*request.param)
    yield result
    env.close()


def test_zero_without_contact(load_run):
    assert np.array_equal(load_run["free"], np.zeros_like(load_run["free"]))


def test_force_is_the_weight_and_torque_is_r_cross_f(load_run):
    base = load_run["base"]
    model = base.robot_model
    g = np.array(GRAVITY)
    weight = MASS * g + load_run["push"]  # the load pushes the tool with its weight (and the push)
    for row in load_run["rows"]:
        # the box rests on the tool only (nothing else holds it), and has come to rest
        assert row["others"] and set(row["others"]) == {base.arm.body}, row["others"]
        assert set(row["links"]) <= base._sensor_links
        assert row["speed"] < 1e-3 and np.abs(row["qd"]).max() < 1e-2
        np.testing.assert_allclose(row["wrench"][:3], weight, rtol=0, atol=1e-2 * MASS * 9.81)
        lever = row["com"] - _flange(model, row["q"])
        expected = np.cross(lever, weight)
        # With the horizontal push, friction carries load and PyBullet's reported contact points and
        # forces close the moment balance to about 10 % only (measured 3.4e-3 of 3.4e-2 N m); a
        # torque about the flange link's centre of mass, 5 mm off the flange, is off by 1.2e-2.
        slack = 0.15 * np.linalg.norm(np.cross(lever, load_run["push"]))
        np.testing.assert_allclose(row["wrench"][3:], expected, rtol=0, atol=2e-3 + slack)
    print(f"\nload offset {load_run['offset']:.4f} m: wrench {np.round(load_run['rows'][-1]['wrench'], 4)}")


def test_torque_is_zero_on_axis_and_not_trivially_zero_off_it(load_run):
    if load_run["offset"] == 0.0 and not load_run["push"].any():
        # the on-axis load has r parallel to F: no torque (up to the box's placement on the axis)
        assert np.linalg.norm(load_run["rows"][-1]["wrench"][3:]) < 2e-3
        return
    torque = load_run["rows"][-1]["wrench"][3:]
    lever = load_run["rows"][-1]["com"] - _flange(load_run["base"].robot_model, load_run["rows"][-1]["q"])
    assert np.linalg.norm(torque) > 0.2 * (MASS * 9.81 * abs(load_run["offset"]) + np.linalg.norm(np.cross(lever, load_run["push"])))


def _storage_by_hand(obs, gamma=200.0, k_p=0.5, k_o=1.0, zeta=0.1):
    """V of eq 10 with section 6's gains: gamma U (eq 18) + 1/2 |qd|^2 (B = I, Remark 4)."""
    import pinocchio as pin

    from dfgym.models import load_robot

    model = _storage_by_hand.model = getattr(_storage_by_hand, "model", None) or load_robot("irb140")
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, obs["q"])
    placement = data.oMf[model.model.getFrameId("tool0")]
    quat = Rotation.from_matrix(placement.rotation).as_quat()  # x, y, z, w
    goal = obs["goal"]
    quat_d = goal[3:] if goal[3:] @ quat >= 0 else -goal[3:]
    e_p = goal[:3] - placement.translation
    s = k_p * e_p @ e_p + k_o * (quat_d - quat) @ (quat_d - quat)
    return gamma * 0.5 * s / (s + zeta) + 0.5 * obs["qd"] @ obs["qd"]


def _port_power(base, obs):
    """qd^T J^T h: PyBullet's Jacobian of the flange link at the flange origin, the wrench there."""
    cid, body = base.world.id, base.arm.body
    link = base.arm.joints[-1]
    movable = [j for j in range(p.getNumJoints(body, physicsClientId=cid))
               if p.getJointInfo(body, j, physicsClientId=cid)[2] != p.JOINT_FIXED]
    q = [0.0] * len(movable)
    for j, value in zip(base.arm.joints, obs["q"]):
        q[movable.index(j)] = float(value)
    # link6's URDF frame is the flange frame; PyBullet's localPosition is taken in the link's URDF
    # frame (not its centre-of-mass frame), so 0 is the flange origin
    linear, angular = p.calculateJacobian(body, link, [0.0, 0.0, 0.0], q, [0.0] * len(q), [0.0] * len(q),
                                          physicsClientId=cid)
    cols = [movable.index(j) for j in base.arm.joints]
    jac = np.vstack([np.asarray(linear)[:, cols], np.asarray(angular)[:, cols]])
    return float(obs["qd"] @ (jac.T @ obs["wrench"]))


def test_passivity_slack_on_the_load_episode_by_hand(load_run):
    base, record, states = load_run["base"], load_run["record"], load_run["states"]
    dt = base.control_dt
    v = np.array([_storage_by_hand(o) for o in states])
    # the port power from PyBullet's Jacobian needs the joints at each state: replay them
    power = []
    for o in states:
        for j, value in zip(base.arm.joints, o["q"]):
            p.resetJointState(base.arm.body, j, float(value), physicsClientId=base.world.id)
        power.append(_port_power(base, o))
    power = np.array(power)
    np.testing.assert_allclose(record.storage, v, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(record.power, power, rtol=1e-6, atol=1e-9)
    assert np.abs(power).max() > 0.0  # the load did work on the arm as it sagged
    work = np.concatenate([[0.0], np.cumsum(0.5 * dt * (power[1:] + power[:-1]))])
    worst = 0.0
    for i in range(len(v)):
        for k in range(i, len(v)):
            worst = max(worst, v[k] - v[i] - (work[k] - work[i]))
    assert not record.new_goal.any()
    assert passivity_slack(record.storage, record.power, dt, record.new_goal) == pytest.approx(worst, rel=1e-9, abs=1e-12)
