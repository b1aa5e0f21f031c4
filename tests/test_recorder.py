"""dfgym/recorder.py end to end, every physical quantity against an independent computation.

- Contact torque T_ext on a torque arm (planar): the arm pressed by a constant torque against a
  post comes to rest, so statics says T_ext = -T (no gravity in the plane); and each contact's
  J_p^T f is recomputed with PyBullet's point Jacobian (the recorder uses Pinocchio's).
- ISO/TS 15066 power and force limiting on the IRB-140: a static human stands in the path of
  the tool; joint 1 is scripted to a constant speed (a ramp of the acceleration reference,
  then zero). Each contact's region comes from the body's name and REFERENCE.md's region of
  that body part (written here); its relative speed from Pinocchio's Jacobian at the contact
  point (the human is static); m_R = M/2 from PyBullet's link masses; v_rel,max = 2 F_max /
  sqrt(mu k) from the REFERENCE.md table, written here; the worst ratio and the violation steps
  by hand.
- Speed and separation monitoring: the robot's speed from PyBullet's link velocities (every
  link frame is a joint origin, i.e. a wire-model point), the separation from PyBullet's closest
  points measured without the env's 1 m cap, S_p by the formula of REFERENCE.md with the
  defaults written here; the episode passes through states beyond the cap whose S_p exceeds it.

Expected values are computed from the states the simulation reached, not from stored numbers.
"""

import math

import gymnasium as gym
import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

import dfgym  # noqa: F401  (registers the ids)
from dfgym.metrics import episode_metrics
from dfgym.planar_scenarios import PlanarScenario
from dfgym.policies import PassivityController
from dfgym.recorder import EpisodeRecorder
from dfgym.sim.human import BODY_NAMES

# ISO/TS 15066 Annex A (REFERENCE.md): F_max (N), k (N/mm), m_H (kg)
ISO = {
    "skull/forehead": (130, 150, 4.4), "face": (65, 75, 4.4), "neck": (150, 50, 1.2),
    "back/shoulders": (210, 35, 40), "chest": (140, 25, 40), "abdomen": (110, 10, 40),
    "pelvis": (180, 25, 40), "upper arm/elbow": (150, 30, 3), "lower arm/wrist": (160, 40, 2),
    "hands/fingers": (140, 75, 0.6), "thighs/knees": (220, 50, 75), "lower legs": (130, 60, 75),
}
# the human's bodies by name, and the body part each one is (REFERENCE.md's regions)
BODY_PART = {
    "head": "skull/forehead", "neck": "neck", "chest": "chest", "abdomen": "abdomen",
    "left_upper_arm": "upper arm/elbow", "right_upper_arm": "upper arm/elbow",
    "left_forearm": "lower arm/wrist", "right_forearm": "lower arm/wrist",
    "left_hand": "hands/fingers", "right_hand": "hands/fingers",
    "left_thigh": "thighs/knees", "right_thigh": "thighs/knees",
    "left_shin": "lower legs", "right_shin": "lower legs",
}
# S_p constants (REFERENCE.md / ISO 13855 walking speed; the recorder's documented defaults)
T_R, DECELERATION, C, Z_D, Z_R, V_H = 0.1, 5.0, 0.1, 0.05, 0.01, 1.6
CAP = 1.0  # the env's min_distance cap (m)


def protective_separation(v):
    t_s = v / DECELERATION
    return V_H * (T_R + t_s) + v * T_R + v * v / (2 * DECELERATION) + C + Z_D + Z_R


def v_rel_max(region, m_r):
    f_max, k_n_mm, m_h = ISO[region]
    if region in ("skull/forehead", "face"):
        return 0.0
    mu = 1.0 / (1.0 / m_h + 1.0 / m_r)
    return 2.0 * f_max / math.sqrt(mu * k_n_mm * 1e3)


def point_velocity(model, link_name, q, qd, point):
    """Velocity of a point fixed to the link named ``link_name`` (Pinocchio, world axes)."""
    data = model.model.createData()
    pin.computeJointJacobians(model.model, data, q)
    joint = model.model.frames[model.model.getFrameId(link_name)].parentJoint
    jac = pin.getJointJacobian(model.model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    twist = jac @ qd
    return twist[:3] + np.cross(twist[3:], point - data.oMi[joint].translation)


def point_jacobian(model, link_name, q, point):
    data = model.model.createData()
    pin.computeJointJacobians(model.model, data, q)
    joint = model.model.frames[model.model.getFrameId(link_name)].parentJoint
    jac = pin.getJointJacobian(model.model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    r = point - data.oMi[joint].translation
    return jac[:3] - np.cross(r[:, None], jac[3:], axis=0)  # v = v_o + w x r = v_o - r x w


def pybullet_point_jacobian(cid, body, link, point, q, joints):
    """PyBullet's positional Jacobian (3, n) of world ``point`` on ``link``, columns in the
    order of ``joints`` (the model's), at joint positions ``q``."""
    movable = [j for j in range(p.getNumJoints(body, physicsClientId=cid))
               if p.getJointInfo(body, j, physicsClientId=cid)[2] != p.JOINT_FIXED]
    positions = [0.0] * len(movable)
    for joint, value in zip(joints, q):
        positions[movable.index(joint)] = float(value)
    # calculateJacobian takes the point from the link's URDF origin (getLinkState's entry 4) in
    # the axes of its centre-of-mass frame (entry 1): with the URDF frame's axes (entry 5) it
    # is off by up to 0.2 m/rad on the Panda, whose inertial frames are rotated
    state = p.getLinkState(body, link, computeForwardKinematics=1, physicsClientId=cid)
    origin, orientation = state[4], state[1]
    rotation = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    local = rotation.T @ (np.asarray(point) - np.asarray(origin))
    zeros = [0.0] * len(movable)
    linear, _ = p.calculateJacobian(body, link, local.tolist(), positions, zeros, zeros, physicsClientId=cid)
    return np.asarray(linear)[:, [movable.index(j) for j in joints]]


def link_names(cid, body):
    return {j: p.getJointInfo(body, j, physicsClientId=cid)[12].decode() for j in range(p.getNumJoints(body, physicsClientId=cid))}


# ------------------------------------------------------------------ contact torque (torque arm)
PRESS = PlanarScenario(start_q=(0.0, 0.3), goal=(1.0, 1.0), obstacles=((0.6, 0.2, 0.1),))


def test_contact_torque_balances_the_applied_torque_at_rest():
    env = gym.make("dfgym/PlanarReach-v1", scenario=PRESS, perturb=False)
    obs, info = env.reset(seed=0)
    base = env.unwrapped
    cid, body = base.world.id, base.arm.body
    recorder = EpisodeRecorder(env, PassivityController.from_env(env).storage)
    recorder.reset(obs, info)
    action = np.array([0.2, 0.0])  # 10 N m on joint 1 turns link 1 onto the post
    for _ in range(1500):
        obs, _, _, _, info = env.step(action)
        recorder.step(obs, info, 0.0)
    contacts = [c for c in p.getContactPoints(bodyA=body, physicsClientId=cid) if c[2] != body]
    assert contacts and {c[3] for c in contacts} == {base.arm.joints[0]}  # link 1 on the post
    by_hand = sum(pybullet_point_jacobian(cid, body, c[3], c[5], obs["q"], base.arm.joints).T
                  @ (c[9] * np.array(c[7]) + c[10] * np.array(c[11]) + c[12] * np.array(c[13])) for c in contacts)
    t_ext = base.arm.contact_torque(obs["q"])
    # PyBullet's and Pinocchio's point Jacobians agree to about 2e-9 relative at this contact
    np.testing.assert_allclose(t_ext, by_hand, rtol=1e-7, atol=1e-7)
    # statics on joint 1 (joint 2 still drifts slowly: its Coriolis coupling is below 1e-3 N m)
    assert abs(obs["qd"][0]) < 1e-6
    assert t_ext[0] == pytest.approx(-action[0] * base.action_scale[0], rel=1e-3)
    # and the recorded port power is qd^T T_ext of those torques
    assert recorder.record().power[-1] == pytest.approx(obs["qd"] @ by_hand, rel=1e-6, abs=1e-12)
    env.close()


def test_contact_torque_on_every_panda_link_against_pybullet():
    """Random torques fold the Panda onto its pedestal and itself: T_ext on each step with
    contacts equals the sum of PyBullet's point Jacobians^T f."""
    env = gym.make("dfgym/FrankaReach-v1")
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    cid, body = base.world.id, base.arm.body
    rng = np.random.default_rng(0)
    links, checked = set(), 0
    for _ in range(2500):
        obs, *_ = env.step(rng.uniform(-1.0, 1.0, 7).astype(np.float32))
        contacts = [c for c in base.arm.contacts() if c[2] != body and c[3] != -1]
        if not contacts:
            continue
        expected = sum(pybullet_point_jacobian(cid, body, c[3], c[5], obs["q"], base.arm.joints).T
                       @ (c[9] * np.array(c[7]) + c[10] * np.array(c[11]) + c[12] * np.array(c[13])) for c in contacts)
        # PyBullet's link states are single precision: ~1e-8 of the largest torque
        np.testing.assert_allclose(base.arm.contact_torque(obs["q"]), expected, rtol=0, atol=1e-7 * np.abs(expected).max())
        links |= {c[3] for c in contacts}
        checked += 1
    assert checked > 100 and len(links) >= 2
    env.close()


# ------------------------------------------------------------------ IRB-140 and a static human
def recorded_cell(human_script, **human_params):
    """IRB140Cycle-v1 with ``human_script``, reset with seed 0, and a recorder on it (the
    passivity controller's storage function, as in ``dfgym eval``)."""
    env = gym.make("dfgym/IRB140Cycle-v1", human_script=human_script, human_params=human_params)
    obs, info = env.reset(seed=0)
    recorder = EpisodeRecorder(env, PassivityController.from_env(env).storage)
    recorder.reset(obs, info)
    return env, obs, recorder


def sweep(human_angle, human_radius, joint1_action, ramp_steps, steps):
    """Joint 1 ramped for ``ramp_steps`` then held at constant speed; a static human at
    (radius, angle) around the base, facing it. Returns what the recorder and the oracles saw."""
    position = (human_radius * math.cos(human_angle), human_radius * math.sin(human_angle))
    env, obs, recorder = recorded_cell("static", position=position, heading=human_angle + math.pi)
    base = env.unwrapped
    cid, body, model = base.world.id, base.arm.body, base.robot_model
    names = link_names(cid, body)
    human = dict(zip(base.human.body_ids, BODY_NAMES))
    links = list(range(p.getNumJoints(body, physicsClientId=cid)))
    out = {k: [] for k in ("speed", "distance", "contacts")}
    previous = obs
    for k in range(steps):
        action = np.zeros(6)
        action[0] = joint1_action if k < ramp_steps else 0.0
        obs, _, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)
        recorder.step(obs, info, 0.0)
        # robot speed: fastest link-frame origin, from PyBullet's link velocities
        speeds = []
        for s in p.getLinkStates(body, links, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=cid):
            com, frame, v, w = (np.array(s[i]) for i in (0, 4, 6, 7))
            speeds.append(np.linalg.norm(v + np.cross(w, frame - com)))
        out["speed"].append(max(speeds))
        # separation without the env's cap
        base.cell.sync()  # the human's bodies wait parked where the robot cannot reach them
        out["distance"].append(base.world.min_distance(body, base.human.body_ids, 10.0))  # PyBullet's closest points
        for c in p.getContactPoints(bodyA=body, physicsClientId=cid):
            if c[2] not in human:
                continue
            point = np.array(c[5])
            v = max(np.linalg.norm(point_velocity(model, names[c[3]], o["q"], o["qd"], point)) for o in (previous, obs))
            out["contacts"].append((k, BODY_PART[human[c[2]]], v, c[2], c[9]))
        previous = obs
    masses = [p.getDynamicsInfo(body, j, physicsClientId=cid)[0] for j in links]
    record = recorder.record()
    env.close()
    return record, {k: v if k == "contacts" else np.array(v) for k, v in out.items()} | {"masses": masses}


@pytest.fixture(scope="module")
def collision():
    # the human's left thigh stands where the tool passes (tool 0.2 m above the table, thigh height)
    return sweep(human_angle=1.6, human_radius=0.6, joint1_action=1.0, ramp_steps=10, steps=300)


def test_effective_mass_is_half_the_moving_mass(collision):
    record, oracle = collision
    moving = sum(oracle["masses"])  # every link after the fixed base; the URDF's inertial masses
    assert moving == pytest.approx(34.56 + 15.99 + 16.98 + 3.74 + 0.30 + 0.055, abs=1e-9)  # REFERENCE.md
    assert record.m_r == pytest.approx(moving / 2.0, rel=1e-12)  # m_R = M/2 + m_L, m_L = 0


def test_contact_regions_and_speeds(collision):
    record, oracle = collision
    contacts = oracle["contacts"]
    assert len(contacts) > 10
    assert record.contact_steps.tolist() == [c[0] for c in contacts]
    assert list(record.contact_regions) == [c[1] for c in contacts]
    np.testing.assert_allclose(record.contact_speeds, [c[2] for c in contacts], rtol=1e-6, atol=1e-9)
    assert record.contact_bodies.tolist() == [c[3] for c in contacts]
    np.testing.assert_array_equal(record.contact_forces, [c[4] for c in contacts])
    # the first contact is made at the tool's scripted speed: joint 1 at 10 * 40 * 0.004 = 1.6 rad/s
    first = record.contact_speeds[0]
    assert first > 0.5


def test_pfl_metrics_by_hand(collision):
    record, oracle = collision
    m_r = sum(oracle["masses"]) / 2.0
    ratios = [v / v_rel_max(region, m_r) for _, region, v, _, _ in oracle["contacts"]]
    violating = {k for (k, region, v, _, _) in oracle["contacts"] if v > v_rel_max(region, m_r)}
    # by force: the normal forces summed per step and body, against 2 F_max of the body's region
    totals = {}
    for k, region, _, body, force in oracle["contacts"]:
        totals[k, body, region] = totals.get((k, body, region), 0.0) + force
    force_ratios = {key: total / (2.0 * ISO[key[2]][0]) for key, total in totals.items()}
    metrics = episode_metrics(record)
    assert metrics["pfl_force_worst_ratio"] == pytest.approx(max(force_ratios.values()), rel=1e-12)
    assert metrics["pfl_force_violation_steps"] == len({key[0] for key, r in force_ratios.items() if r > 1.0})
    assert metrics["pfl_worst_ratio"] == pytest.approx(max(ratios), rel=1e-6)
    assert metrics["pfl_violation_steps"] == len(violating)
    assert metrics["pfl_head_contacts"] == 0
    assert max(ratios) > 1.0 and 0 < len(violating) < len({c[0] for c in oracle["contacts"]})  # both kinds
    assert max(force_ratios.values()) > 0.1  # the forces were checked, not only zeros


def check_ssm(record, oracle, dt):
    speed, distance = oracle["speed"], oracle["distance"]
    # PyBullet's link velocities are single precision: ~1e-8 m/s where the arm creeps against the human
    np.testing.assert_allclose(record.robot_speed[1:], speed, rtol=1e-6, atol=1e-7)
    s_p = protective_separation(speed)
    # the recorder's separation is not capped (PyBullet's closest points, searched to 10 m here)
    np.testing.assert_allclose(record.human_distance, distance, rtol=0, atol=1e-6)
    expected = dt * np.count_nonzero(distance < s_p)
    assert episode_metrics(record)["ssm_time_below"] == pytest.approx(expected, abs=1e-12)
    return s_p


def test_ssm_time_in_the_collision_run(collision):
    record, oracle = collision
    check_ssm(record, oracle, record.dt)


def test_ssm_time_beyond_the_cap():
    """The human 1.9 m out on the x axis; joint 1 swings the arm past it at full speed: the
    separation is 1.2-1.6 m, beyond the env's cap, while S_p at about 1.9 m/s is 1.6 m."""
    record, oracle = sweep(human_angle=0.0, human_radius=1.9, joint1_action=-1.0, ramp_steps=25, steps=250)
    s_p = check_ssm(record, oracle, record.dt)
    beyond = oracle["distance"] >= CAP
    assert beyond.all()  # every state is beyond the cap here ...
    below = oracle["distance"] < s_p
    # ... and some are below S_p and some not: the capped value alone would call them all below
    assert below.any() and (~below & (s_p > CAP)).any()
    print(f"\nbeyond the cap: {below.sum()} of {len(below)} steps below S_p")


def test_contact_speeds_with_a_moving_human():
    """The human's hand and forearm reach into the held arm (the robot moves only as the contacts
    push it): relative speeds by hand from PyBullet's body poses before and after each step
    (centre and capsule axis, the axis turned by the smallest rotation) and Pinocchio's link
    velocities; the human's own speed dominates, so a recorder that ignored it would fail."""
    env, obs, recorder = recorded_cell("reach_into_workspace", target=(0.45, 0.1, 0.45), start_time=0.2,
                                       reach_time=0.6, hold_time=0.3, return_time=0.6)
    base = env.unwrapped
    cid, body, model = base.world.id, base.arm.body, base.robot_model
    names = link_names(cid, body)
    human = dict(zip(base.human.body_ids, BODY_NAMES))

    def poses():
        out = {}
        for b in human:
            centre, orientation = p.getBasePositionAndOrientation(b, physicsClientId=cid)
            out[b] = np.array(centre), np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)[:, 2]
        return out

    before, previous, expected, human_speeds = poses(), obs, [], []
    for k in range(450):
        obs, _, _, _, info = env.step(np.zeros(6))
        recorder.step(obs, info, 0.0)
        after = poses()
        for c in p.getContactPoints(bodyA=body, physicsClientId=cid):
            if c[2] not in human:
                continue
            point = np.array(c[5])
            (c0, z0), (c1, z1) = before[c[2]], after[c[2]]
            z0 = z0 if z0 @ z1 >= 0.0 else -z0
            v_human = (c1 - c0) / base.control_dt + np.cross(np.cross(z0, z1) / base.control_dt, point - c1)
            v = max(np.linalg.norm(point_velocity(model, names[c[3]], o["q"], o["qd"], point) - v_human)
                    for o in (previous, obs))
            expected.append((k, BODY_PART[human[c[2]]], v))
            human_speeds.append(np.linalg.norm(v_human))
        before, previous = after, obs
    record = recorder.record()
    env.close()
    assert len(expected) > 50 and max(human_speeds) > 0.5  # a fast hand, not a resting one
    assert record.contact_steps.tolist() == [e[0] for e in expected]
    assert list(record.contact_regions) == [e[1] for e in expected]
    np.testing.assert_allclose(record.contact_speeds, [e[2] for e in expected], rtol=1e-6, atol=1e-6)
