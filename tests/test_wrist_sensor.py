"""The IRB-140's wrist force/torque sensor against a known load, and inequality (13) on that episode.

Three loads, each put on the tool-side links where PyBullet's own collision geometry says they
are (read at run time: the shapes may change), and left to come to rest:

* on-axis: the tool points up (q5 = -pi/2) and a box sits on the top of the tool (getAABB);
* off-axis: the zero pose (forearm and wrist horizontal, q5 = 0); a thin plate lies across the
  top of the wrist capsule's cylindrical part at an axial offset from the flange (the line
  contact along the axis is stable along it; the flange-side cap is hemispherical, where a box
  cannot rest), away from joint 5 where link4's capsule pokes above the wrist's;
* pushed: the same plate with a known force on it, along the wrist axis towards the flange and
  down (friction holds it).

Statics says what the sensor must read once the load rests: the load pushes on the tool with
F = m g + push and, about the flange origin, tau = (c - o) x F with c the load's centre of mass
(PyBullet) and o the flange (Pinocchio's forward kinematics of the joint reading). Without
contact the reading is exactly zero.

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
# the zero pose itself: forearm and wrist horizontal (q5 = 0), the wrist capsule's axis along x
WRIST_LEVEL = np.zeros(6)
AXIAL = 0.015  # m: the plate's centre from the flange along the wrist axis (it spans 5-25 mm)
# A 1.5 kg box on the level wrist rocks about the axis and creeps off within a second (the
# flange link's inertia about the axis is 2.5e-5 kg m^2); this 0.5 kg plate, 1 cm thick (centre
# of mass well below the wrist radius of 3.5 cm), rests to 1e-5 m/s. Pushes across the axis or
# towards joint 5 make it rock too.
CASES = {
    "on-axis": dict(q=TOOL_UP, mass=1.5, half=(0.02, 0.02, 0.01), where="top", push=(0.0, 0.0)),
    "off-axis": dict(q=WRIST_LEVEL, mass=0.5, half=(0.01, 0.04, 0.005), where="wrist", push=(0.0, 0.0)),
    # push (N): along the wrist axis towards the flange, and down
    "pushed": dict(q=WRIST_LEVEL, mass=0.5, half=(0.01, 0.04, 0.005), where="wrist", push=(1.0, 0.5)),
}
SETTLE = 300  # 1.2 s for the load to come to rest on the tool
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
    boxes = [p.getAABB(body, link, physicsClientId=cid) for link in sorted(base.arm.sensor_links)]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return 0.5 * (lo[:2] + hi[:2]), hi[2]


def _wrist_capsule(base):
    """The flange link's collision capsule, from PyBullet at the current joint state: the end
    nearer the flange, the unit axis from there towards the other end, radius and length."""
    cid, body, link = base.world.id, base.arm.body, base.arm.joints[-1]
    (shape,) = p.getCollisionShapeData(body, link, physicsClientId=cid)
    assert shape[2] == p.GEOM_CAPSULE, shape
    length, radius = shape[3][:2]
    state = p.getLinkState(body, link, computeForwardKinematics=1, physicsClientId=cid)
    # the collision frame is given in the link's inertial frame (state[0:2]); its z is the axis
    centre, orientation = p.multiplyTransforms(state[0], state[1], shape[5], shape[6])
    axis = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)[:, 2]
    ends = [np.array(centre) + s * 0.5 * length * axis for s in (1.0, -1.0)]
    flange = np.array(state[4])
    if np.linalg.norm(ends[1] - flange) < np.linalg.norm(ends[0] - flange):
        ends.reverse()
    return ends[0], (ends[1] - ends[0]) / length, radius, length


def _placement(base, case):
    """Where the load's centre starts (1 mm above the tool) and the push on it (world, N)."""
    half = case["half"]
    if case["where"] == "top":
        centre, top = _top_of_tool(base)
        return np.array([centre[0], centre[1], top + half[2] + 1e-3]), np.zeros(3)
    end, axis, radius, _ = _wrist_capsule(base)
    assert abs(axis[2]) < 1e-3, axis  # the wrist is level: the plate lies on its top line
    position = end + AXIAL * axis + [0.0, 0.0, radius + half[2] + 1e-3]
    along, down = case["push"]
    return position, -along * axis + [0.0, 0.0, -down]


def _load_run(case):
    env = gym.make("dfgym/IRB140Cycle-v1", **ABSENT)
    obs, info = env.reset(seed=0)
    base = env.unwrapped
    cid = base.world.id
    base.arm.reset(case["q"], np.zeros(6))
    base.arm.q_ref, base.arm.qd_ref = case["q"].copy(), np.zeros(6)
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
    position, push = _placement(base, case)
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=case["half"], physicsClientId=cid)
    load = p.createMultiBody(case["mass"], shape, basePosition=position.tolist(), physicsClientId=cid)
    p.changeDynamics(load, -1, lateralFriction=1.0, physicsClientId=cid)
    rows = []
    for _ in range(SETTLE + MEASURE):
        # a known push on the box (below friction's limit): the tool then holds it too
        com, _ = p.getBasePositionAndOrientation(load, physicsClientId=cid)
        p.applyExternalForce(load, -1, push.tolist(), com, p.WORLD_FRAME, physicsClientId=cid)
        obs, _, _, _, info = env.step(hold)
        recorder.step(obs, info, 0.0)
        states.append(obs)
        com, _ = p.getBasePositionAndOrientation(load, physicsClientId=cid)
        velocity, _ = p.getBaseVelocity(load, physicsClientId=cid)
        contacts = p.getContactPoints(bodyA=load, physicsClientId=cid)
        rows.append(dict(wrench=obs["wrench"].copy(), com=np.array(com), speed=np.linalg.norm(velocity),
                         q=obs["q"].copy(), qd=obs["qd"].copy(), others=[c[2] for c in contacts],
                         links=[c[4] for c in contacts], points=np.array([c[6] for c in contacts])))
    record = recorder.record()
    result = dict(free=np.array(free), rows=rows[SETTLE:], record=record, states=states, base=base,
                  policy=policy, case=case, mass=case["mass"], push=push)
    return env, result


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def load_run(request):
    env, result = _load_run(CASES[request.param])
    yield result
    env.close()


def test_zero_without_contact(load_run):
    assert np.array_equal(load_run["free"], np.zeros_like(load_run["free"]))


def test_force_is_the_weight_and_torque_is_r_cross_f(load_run):
    base = load_run["base"]
    model = base.robot_model
    mass = load_run["mass"]
    load = mass * np.array(GRAVITY) + load_run["push"]  # what the load pushes the tool with
    if load_run["case"]["where"] == "wrist":
        # on the cylindrical part of the wrist capsule (not its cap, nor link4's), on its top line
        end, axis, radius, length = _wrist_capsule(base)
        for row in load_run["rows"]:
            axial = (row["points"] - end) @ axis
            radial = np.linalg.norm(row["points"] - end - np.outer(axial, axis), axis=1)
            assert axial.min() > 0.0 and axial.max() < min(length, 0.03), axial
            np.testing.assert_allclose(radial, radius, atol=1e-3)
            assert (row["points"][:, 2] > end[2] + radius - 1e-3).all()
    worst = np.zeros(2)
    for row in load_run["rows"]:
        # the box rests on the tool only (nothing else holds it), and has come to rest
        assert row["others"] and set(row["others"]) == {base.arm.body}, row["others"]
        assert set(row["links"]) <= base.arm.sensor_links
        assert row["speed"] < 1e-3 and np.abs(row["qd"]).max() < 1e-2
        np.testing.assert_allclose(row["wrench"][:3], load, rtol=0, atol=1e-2 * mass * 9.81)
        expected = np.cross(row["com"] - _flange(model, row["q"]), load)
        np.testing.assert_allclose(row["wrench"][3:], expected, rtol=0, atol=2e-3)
        worst = np.maximum(worst, [np.abs(row["wrench"][:3] - load).max(), np.abs(row["wrench"][3:] - expected).max()])
    print(f"\nwrench {np.round(load_run['rows'][-1]['wrench'], 4)}; worst |dF| {worst[0]:.1e} N, |dtau| {worst[1]:.1e} N m")


def test_torque_is_zero_on_axis_and_not_trivially_zero_off_it(load_run):
    last = load_run["rows"][-1]
    torque = last["wrench"][3:]
    lever = last["com"] - _flange(load_run["base"].robot_model, last["q"])
    if load_run["case"]["where"] == "top":
        # the on-axis load has r parallel to F: no torque (up to the box's placement on the axis)
        assert np.linalg.norm(lever[:2]) < 1e-3
        assert np.linalg.norm(torque) < 2e-3
        return
    # the plate's centre is AXIAL off the flange along the level wrist: the weight's moment alone
    # is m g AXIAL (7e-2 N m), and the torque must be the bulk of r x F, not a small residue
    assert abs(np.linalg.norm(lever[:2]) - AXIAL) < 2e-3
    expected = np.cross(lever, load_run["mass"] * np.array(GRAVITY) + load_run["push"])
    assert np.linalg.norm(expected) > 2e-2
    assert np.linalg.norm(torque) > 0.9 * np.linalg.norm(expected)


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


def test_wrench_under_random_contacts_is_the_saturated_sum_of_pybullets_forces():
    """Random actions drive the IRB-140's tool into the table, the pedestal and itself: on every
    step the reading is the sum over PyBullet's contact points on the sensor's side of F = f_n n
    + f_1 d_1 + f_2 d_2 and (p - o) x F, clipped at the sensor's range; the run holds readings
    inside the range, and saturated ones. PyBullet finds the contacts before it integrates the
    step, so their points lie on the links at the previous step's q (on the collision capsules to
    rounding) and o is the flange there (Pinocchio's forward kinematics of that q)."""
    from dfgym.envs.core import WRENCH_RANGE

    env = gym.make("dfgym/IRB140Cycle-v1")
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    model = base.robot_model
    rng = np.random.default_rng(0)
    counts = {"contact": 0, "saturated": 0}
    for _ in range(3000):
        flange = _flange(model, obs["q"])
        obs, *_ = env.step(rng.uniform(-1.0, 1.0, 6).astype(np.float32))
        sensed = [c for c in p.getContactPoints(bodyA=base.arm.body, physicsClientId=base.world.id)
                  if c[3] in base.arm.sensor_links]
        expected = np.zeros(6)
        for c in sensed:
            force = sum(magnitude * np.array(direction) for magnitude, direction in ((c[9], c[7]), (c[10], c[11]), (c[12], c[13])))
            expected += np.concatenate([force, np.cross(np.array(c[5]) - flange, force)])
        clipped = np.clip(expected, -WRENCH_RANGE, WRENCH_RANGE)
        # PyBullet's and Pinocchio's flange agree to about 4e-8 m: the torques to that times |F|
        np.testing.assert_allclose(obs["wrench"], clipped, rtol=1e-6, atol=1e-7 * (1.0 + np.abs(expected[:3]).sum()))
        counts["contact"] += bool(sensed)
        counts["saturated"] += bool((np.abs(expected) > WRENCH_RANGE).any())
    assert counts["contact"] > 100 and counts["saturated"] > 5, counts
    env.close()
