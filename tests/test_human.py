"""dfgym.sim.human, skeleton and human_scripts against REFERENCE.md's body numbers, the
bodies PyBullet reports, finite differences and the IRB-140 cell's geometry."""

from __future__ import annotations

import cmath
import contextlib
import io
import math
import subprocess
import sys

import numpy as np
import pybullet as p
import pytest

from dfgym.sim import human_scripts
from dfgym.sim import skeleton as skeleton_module
from dfgym.sim.human import BODY_NAMES, POINT_NAMES, Human, _place_capsules
from dfgym.sim.human_scripts import CELL_RADIUS, SCRIPTS, make_script
from dfgym.sim.skeleton import KEYPOINT_INDEX, POSE_NAMES, POSE_SIZE, Skeleton, standing_pose
from dfgym.sim.world import World

# REFERENCE.md, Drillis and Contini fractions of H, and radii (m) at H = 1.75 m.
FRACTION = {"upper_arm": 0.186, "forearm": 0.146, "hand": 0.108, "thigh": 0.245, "shank": 0.246,
            "torso": 0.288, "head": 0.130, "shoulder_width": 0.259, "hip_width": 0.191,
            "shoulder_height": 0.818, "hip_height": 0.530}
RADIUS = {"upper_arm": 0.043, "forearm": 0.033, "hand": 0.043, "thigh": 0.08, "shin": 0.05,
          "neck": 0.06, "chest": 0.127, "head": 0.10}
ISO_REGIONS = {"skull/forehead", "face", "neck", "back/shoulders", "chest", "abdomen", "pelvis",
               "upper arm/elbow", "lower arm/wrist", "hands/fingers", "thighs/knees", "lower legs"}
FLOOR_Z = -0.75
FD_STEP = 1e-5
# central differences with h = 1e-5 of functions with third derivatives O(10): error ~1e-9
FD_ATOL = 1e-7
SEEDS = (0, 1, 2, 3, 4)
TIMES = np.arange(0.0, 40.0, 0.02)


@pytest.fixture
def world():
    w = World(0.004)
    yield w
    w.close()


def random_pose(rng: np.random.Generator) -> np.ndarray:
    pose = rng.uniform(-1.5, 1.5, POSE_SIZE)
    pose[:2] = rng.uniform(-2.0, 2.0, 2)
    pose[2] = rng.uniform(-math.pi, math.pi)
    return pose


def capsule(world: World, body: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(centre, axis end 1, ...) from PyBullet: centre, unit axis, cap-centre distance, radius."""
    pos, orn = world.client.getBasePositionAndOrientation(body)
    axis = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
    shape = world.client.getCollisionShapeData(body, -1)[0]
    kind, dims = shape[2], shape[3]
    if kind == p.GEOM_SPHERE:
        return np.array(pos), axis, 0.0, dims[0]
    assert kind == p.GEOM_CAPSULE
    return np.array(pos), axis, dims[0], dims[1]


def ends(world: World, human: Human, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The two cap centres of a body, lower one first."""
    c, axis, length, _ = capsule(world, human.body_ids[BODY_NAMES.index(name)])
    a, b = c - 0.5 * length * axis, c + 0.5 * length * axis
    return (a, b) if a[2] <= b[2] else (b, a)


@pytest.mark.parametrize("height", [1.75, 1.6])
def test_segment_lengths_and_radii_are_reference_fractions(world, height):
    human = Human(world, height=height, floor_z=FLOOR_Z)
    scale = height / 1.75
    expected = {"left_upper_arm": ("upper_arm", "upper_arm"),
                "left_forearm": ("forearm", "forearm"),
                "right_thigh": ("thigh", "thigh"), "right_shin": ("shank", "shin")}
    for body, (segment, kind) in expected.items():
        _, _, length, radius = capsule(world, human.body_ids[BODY_NAMES.index(body)])
        assert length == pytest.approx(FRACTION[segment] * height, rel=1e-12)
        assert radius == pytest.approx(RADIUS[kind] * scale, rel=1e-12)
    lengths = {n: capsule(world, human.body_ids[BODY_NAMES.index(n)])[2] for n in BODY_NAMES}
    assert lengths["chest"] + lengths["abdomen"] == pytest.approx(FRACTION["torso"] * height)
    assert lengths["neck"] == pytest.approx((1 - FRACTION["head"] - FRACTION["shoulder_height"])
                                            * height)
    assert lengths["head"] == lengths["left_hand"] == 0.0  # spheres
    for kind in ("head", "hand", "chest", "neck"):
        body = {"hand": "right_hand"}.get(kind, kind)
        assert capsule(world, human.body_ids[BODY_NAMES.index(body)])[3] == pytest.approx(
            RADIUS[kind] * scale)


def test_standing_landmarks(world):
    h = 1.75
    human = Human(world, height=h, floor_z=FLOOR_Z)
    human.set_pose(standing_pose(0.3, -0.2, 0.7))
    shoulders = [ends(world, human, f"{s}_upper_arm")[1] for s in ("left", "right")]
    hips = [ends(world, human, f"{s}_thigh")[1] for s in ("left", "right")]
    for point in shoulders:
        assert point[2] == pytest.approx(FLOOR_Z + FRACTION["shoulder_height"] * h)
    for point in hips:
        assert point[2] == pytest.approx(FLOOR_Z + FRACTION["hip_height"] * h)
    width = np.linalg.norm(shoulders[0] - shoulders[1])
    assert width == pytest.approx(FRACTION["shoulder_width"] * h)
    assert np.linalg.norm(hips[0] - hips[1]) == pytest.approx(FRACTION["hip_width"] * h)
    head = capsule(world, human.body_ids[BODY_NAMES.index("head")])[0]
    assert head[2] == pytest.approx(FLOOR_Z + (1 - FRACTION["head"] / 2) * h)
    np.testing.assert_allclose(head[:2], (0.3, -0.2), atol=1e-12)
    # facing the heading: the left shoulder is to the left of the heading direction
    left = np.array([-math.sin(0.7), math.cos(0.7)])
    assert (shoulders[0][:2] - head[:2]) @ left == pytest.approx(FRACTION["shoulder_width"] * h / 2)


def test_bodies_chain_and_points_are_at_the_documented_places(world):
    h = 1.75
    human = Human(world, height=h, floor_z=FLOOR_Z)
    rng = np.random.default_rng(7)
    for _ in range(5):
        pose = random_pose(rng)
        human.set_pose(pose)
        kp = human.skeleton.keypoints(pose)

        def joint(name: str) -> np.ndarray:
            return kp[KEYPOINT_INDEX[name]]

        # every capsule's axis runs between its two joints
        chain = {"abdomen": ("hip_centre", "mid_torso"), "chest": ("mid_torso", "shoulder_centre"),
                 "neck": ("shoulder_centre", "chin")}
        for s in ("left", "right"):
            chain[f"{s}_upper_arm"] = (f"{s}_shoulder", f"{s}_elbow")
            chain[f"{s}_forearm"] = (f"{s}_elbow", f"{s}_wrist")
            chain[f"{s}_thigh"] = (f"{s}_hip", f"{s}_knee")
            chain[f"{s}_shin"] = (f"{s}_knee", f"{s}_ankle")
        for body, (j1, j2) in chain.items():
            a, b = ends(world, human, body)
            pair = sorted((joint(j1), joint(j2)), key=lambda v: v[2])
            np.testing.assert_allclose(a, pair[0], atol=1e-12)
            np.testing.assert_allclose(b, pair[1], atol=1e-12)
        # hands: sphere centres half a hand beyond the wrist, along the forearm
        for s in ("left", "right"):
            wrist, elbow = joint(f"{s}_wrist"), joint(f"{s}_elbow")
            centre = capsule(world, human.body_ids[BODY_NAMES.index(f"{s}_hand")])[0]
            direction = (wrist - elbow) / np.linalg.norm(wrist - elbow)
            np.testing.assert_allclose(centre, wrist + 0.5 * FRACTION["hand"] * h * direction,
                                       atol=1e-12)
        # points of interest: mid upper arm, mid forearm, chest centre, head centre
        points = human.points(pose)
        assert points.shape == (6, 3) and len(POINT_NAMES) == 6
        hip, shoulder = joint("hip_centre"), joint("shoulder_centre")
        expected = {
            "left_upper_arm": (joint("left_shoulder") + joint("left_elbow")) / 2,
            "left_forearm": (joint("left_elbow") + joint("left_wrist")) / 2,
            "right_upper_arm": (joint("right_shoulder") + joint("right_elbow")) / 2,
            "right_forearm": (joint("right_elbow") + joint("right_wrist")) / 2,
            "torso": hip + 0.75 * (shoulder - hip),
            "head": capsule(world, human.body_ids[BODY_NAMES.index("head")])[0],
        }
        body_of = {"torso": "chest"}
        for i, name in enumerate(POINT_NAMES):
            np.testing.assert_allclose(points[i], expected[name], atol=1e-12)
            centre = capsule(world, human.body_ids[BODY_NAMES.index(body_of.get(name, name))])[0]
            np.testing.assert_allclose(points[i], centre, atol=1e-12)


def test_regions_cover_every_body_with_iso_names(world):
    human = Human(world)
    assert len(human.body_ids) == len(BODY_NAMES) == 14
    assert set(human.regions) == set(human.body_ids)
    assert set(human.regions.values()) <= ISO_REGIONS
    region = dict(zip(BODY_NAMES, (human.regions[b] for b in human.body_ids)))
    assert region["head"] == "skull/forehead" and region["neck"] == "neck"
    assert region["left_forearm"] == region["right_forearm"] == "lower arm/wrist"
    assert region["left_upper_arm"] == "upper arm/elbow" and region["right_hand"] == "hands/fingers"
    assert region["left_thigh"] == "thighs/knees" and region["right_shin"] == "lower legs"
    assert region["chest"] == "chest"


def test_a_ball_resting_on_the_head_is_a_skull_contact(world):
    human = Human(world, floor_z=FLOOR_Z, pose=standing_pose(2.0, 0.0, 0.0))
    head = human.body_ids[BODY_NAMES.index("head")]
    top = world.client.getBasePositionAndOrientation(head)[0][2] + 0.10
    ball = world.create_sphere(0.05, (2.0, 0.0, top + 0.05), mass=0.5)
    for _ in range(250):
        world.step()
    reading = world.contact_force(ball)
    assert reading.total == pytest.approx(0.5 * 9.81, rel=0.01)
    assert {human.regions[b] for b in reading.bodies.tolist()} == {"skull/forehead"}


def test_point_velocities_are_the_derivative_of_the_points():
    skeleton = Skeleton(1.75, FLOOR_Z)
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose, rate = random_pose(rng), rng.normal(size=POSE_SIZE)
        points, velocities = skeleton.points_and_velocities(pose, rate)
        np.testing.assert_array_equal(points, skeleton.points(pose))
        fd = (skeleton.points(pose + FD_STEP * rate)
              - skeleton.points(pose - FD_STEP * rate)) / (2 * FD_STEP)
        np.testing.assert_allclose(velocities, fd, atol=FD_ATOL)


def script_cases():
    return [("static", None, {}), ("walk_in_and_leave", None, {}),
            ("reach_into_workspace", None, {}),
            *[("random_walk", np.random.default_rng(s), {}) for s in SEEDS[:2]]]


@pytest.mark.parametrize("name,rng,params", script_cases())
def test_script_rates_and_point_velocities_match_finite_differences(name, rng, params):
    script = make_script(name, rng, **params)
    skeleton = Skeleton(1.75, FLOOR_Z)
    for t in np.linspace(0.0, 40.0, 201):
        pose, rate = script(t)
        fd = (script(t + FD_STEP)[0] - script(t - FD_STEP)[0]) / (2 * FD_STEP)
        np.testing.assert_allclose(rate, fd, atol=FD_ATOL)
        _, velocities = skeleton.points_and_velocities(pose, rate)
        fd = (skeleton.points(script(t + FD_STEP)[0])
              - skeleton.points(script(t - FD_STEP)[0])) / (2 * FD_STEP)
        np.testing.assert_allclose(velocities, fd, atol=FD_ATOL)


def torso_track(script) -> tuple[np.ndarray, np.ndarray]:
    skeleton = Skeleton(1.75, FLOOR_Z)
    out = [skeleton.points_and_velocities(*script(t)) for t in TIMES]
    return (np.array([o[0][POINT_NAMES.index("torso")] for o in out]),
            np.array([o[1][POINT_NAMES.index("torso")] for o in out]))


def test_walk_in_and_leave_timing_and_speed():
    torso, velocity = torso_track(make_script("walk_in_and_leave"))
    r = np.hypot(torso[:, 0], torso[:, 1])
    assert (r[TIMES < 6.0] > CELL_RADIUS).all()
    assert (r[(TIMES > 9.0) & (TIMES < 31.0)] < 1.5).all()
    assert (r[TIMES > 35.0] > CELL_RADIUS).all()
    crossings = TIMES[1:][np.diff(r < CELL_RADIUS)]
    assert len(crossings) == 2
    assert crossings[0] == pytest.approx(7.0, abs=0.3)
    assert crossings[1] == pytest.approx(33.0, abs=0.3)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    assert 1.1 <= speed.max() <= 1.5


def test_walk_in_and_leave_works_beside_the_table():
    script = make_script("walk_in_and_leave")
    skeleton = Skeleton(1.75, FLOOR_Z)
    hand_radius = 0.043
    for t in np.arange(9.5, 31.0, 0.05):
        pose, _ = script(t)
        kp = skeleton.keypoints(pose)
        torso = skeleton.points(pose)[POINT_NAMES.index("torso")]
        # the torso stays out of the robot's reach (0.81 m) and 0.4-0.8 m from its path
        assert math.hypot(torso[0], torso[1]) > 0.81 + 0.127
        path_distance = math.hypot(pose[0] - 0.5, max(0.0, abs(pose[1] + 0.1) - 0.3))
        assert 0.4 <= path_distance <= 0.8
        for s in ("left", "right"):  # hands over the table top, above it
            hand = kp[KEYPOINT_INDEX[f"{s}_hand"]]
            assert 0.3 <= hand[0] <= 0.9 and -0.8 <= hand[1] <= 0.6
            assert hand[2] > hand_radius
    # stands still while working, and at the start and the end
    for t in (0.0, 4.0, 12.0, 20.0, 30.0, 36.0, 40.0):
        assert np.hypot(*script(t)[1][:2]) == 0.0


@pytest.mark.parametrize("seed", SEEDS)
def test_random_walk_bounded_smooth_and_seeded(seed):
    params = dict(x_range=(1.1, 1.9), y_range=(-1.3, 1.1), keep_out_radius=1.0)
    script = make_script("random_walk", np.random.default_rng(seed), **params)
    torso, velocity = torso_track(script)
    assert (torso[:, 0] >= 1.1).all() and (torso[:, 0] <= 1.9).all()
    assert (torso[:, 1] >= -1.3).all() and (torso[:, 1] <= 1.1).all()
    assert (np.hypot(torso[:, 0], torso[:, 1]) >= 1.0).all()
    assert np.hypot(velocity[:, 0], velocity[:, 1]).max() <= 1.6
    again = make_script("random_walk", np.random.default_rng(seed), **params)
    other = make_script("random_walk", np.random.default_rng(seed + 100), **params)
    for t in (0.0, 3.3, 17.0, 39.9):
        np.testing.assert_array_equal(script(t)[0], again(t)[0])
        np.testing.assert_array_equal(script(t)[1], again(t)[1])
        assert not np.array_equal(script(t)[0], other(t)[0])


def test_random_walk_speed_cap_binds():
    script = make_script("random_walk", np.random.default_rng(0), period_range=(0.5, 1.0),
                         max_speed=0.5)
    _, velocity = torso_track(script)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    assert 0.2 < speed.max() <= 0.5


def test_scripts_are_pure_functions_of_time():
    for name, rng, params in script_cases():
        script = make_script(name, rng, **params)
        times = np.random.default_rng(0).permutation(TIMES[::10])
        shuffled = {t: script(t) for t in times}
        for t in sorted(times):
            pose, rate = script(t)
            np.testing.assert_array_equal(pose, shuffled[t][0])
            np.testing.assert_array_equal(rate, shuffled[t][1])


def test_reach_into_workspace_touches_the_target_and_returns():
    target = (0.5, -0.1, 0.2)
    script = make_script("reach_into_workspace", target=target, start_time=2.0, reach_time=1.0,
                         hold_time=1.0, return_time=1.5)
    skeleton = Skeleton(1.75, FLOOR_Z)
    hand = KEYPOINT_INDEX["right_hand"]
    np.testing.assert_allclose(script.hand_position, target, atol=1e-12)
    for t in (3.0, 3.5, 4.0):
        np.testing.assert_allclose(skeleton.keypoints(script(t)[0])[hand], target, atol=1e-12)
    for t in (0.0, 1.99, 5.5, 10.0):
        pose, rate = script(t)
        np.testing.assert_array_equal(pose, script(0.0)[0])
        assert not rate.any()
    # out of reach: the hand stops on the line from the shoulder to the target
    far = (0.0, -0.1, 0.2)
    script = make_script("reach_into_workspace", target=far)
    pose = script(3.5)[0]
    kp = skeleton.keypoints(pose)
    shoulder = kp[KEYPOINT_INDEX["right_shoulder"]]
    to_hand, to_target = kp[hand] - shoulder, np.array(far) - shoulder
    reach = 0.999 * (0.186 + 0.146 + 0.108 / 2) * 1.75
    assert np.linalg.norm(to_hand) == pytest.approx(reach)
    np.testing.assert_allclose(to_hand / reach, to_target / np.linalg.norm(to_target), atol=1e-9)


def test_registry_and_bad_parameters():
    assert set(SCRIPTS) == {"static", "walk_in_and_leave", "varied_walk_in", "reach_into_workspace", "random_walk"}
    with pytest.raises(ValueError, match="known scripts: static, walk_in_and_leave"):
        make_script("dance")
    bad = [
        ("walk_in_and_leave", {"speed": -1.0}, "speed"),
        ("walk_in_and_leave", {"leave_time": 8.0}, "leave_time"),
        ("walk_in_and_leave", {"start": (1.0, 0.0)}, "start"),
        ("walk_in_and_leave", {"work_position": (3.0, 0.0)}, "work_position"),
        ("walk_in_and_leave", {"ramp": 0.0}, "ramp"),
        ("reach_into_workspace", {"reach_time": -1.0}, "reach_time"),
        ("reach_into_workspace", {"hold_time": math.nan}, "hold_time"),
        ("reach_into_workspace", {"arm": "middle"}, "arm"),
        ("reach_into_workspace", {"target": (0.5, 0.2)}, "target"),
        ("static", {"position": (0.0, math.inf)}, "position"),
        ("random_walk", {"max_speed": 2.0}, "max_speed"),
        ("random_walk", {"x_range": (1.9, 1.1)}, "x_range"),
        ("random_walk", {"x_range": (0.2, 1.0), "y_range": (-0.5, 0.5)}, "keep_out_radius"),
        ("random_walk", {"period_range": (-1.0, 2.0)}, "period_range"),
        ("random_walk", {"n_terms": 0}, "n_terms"),
        ("varied_walk_in", {"speed_range": (1.0, 2.0)}, "speed_range"),
        ("varied_walk_in", {"enter_time_range": (9.0, 5.0)}, "enter_time_range"),
        ("varied_walk_in", {"start_radius": 1.5}, "start_radius"),
        ("varied_walk_in", {"work_duration_range": (2.0, 20.0)}, "work_duration_range"),
        ("varied_walk_in", {"speed_range": (0.2, 1.0)}, "work_duration_range"),  # 2 (2 / 0.2 + 0.5) + 2 = 23 s > 20 s
        ("varied_walk_in", {"work_x_range": (3.0, 3.5)}, "work_position"),
    ]
    for name, params, word in bad:
        with pytest.raises(ValueError, match=word):
            make_script(name, np.random.default_rng(0), **params)
    for name in ("random_walk", "varied_walk_in"):
        with pytest.raises(ValueError, match="rng"):
            make_script(name)
    with pytest.raises(ValueError, match="t must be finite"):
        make_script("static")(math.nan)


def test_bad_poses_and_sizes(world):
    human = Human(world)
    with pytest.raises(ValueError, match="pose"):
        human.set_pose(np.zeros(13))
    with pytest.raises(ValueError, match="pose"):
        human.points(np.full(POSE_SIZE, np.nan))
    with pytest.raises(ValueError, match="pose_dot"):
        human.points_and_velocities(np.zeros(POSE_SIZE), np.zeros((2, 7)))
    with pytest.raises(ValueError, match="height"):
        Human(world, height=0.3)
    with pytest.raises(ValueError, match="floor_z"):
        Skeleton(floor_z=math.nan)


# --- the compiled kernels against the formulas they replaced ----------------------------------

def oracle_keypoints(q, height: float = 1.75, floor_z: float = FLOOR_Z) -> list:
    """The pure-Python kinematics the kernel replaced (works on floats or complex numbers)."""
    sin, cos = (cmath.sin, cmath.cos) if any(isinstance(v, complex) for v in q) else (
        math.sin, math.cos)
    f = {k: v * height for k, v in FRACTION.items()}
    torso, neck = f["torso"], height - f["head"] - f["shoulder_height"]
    x, y, heading, pitch = q[0], q[1], q[2], q[3]
    ch, sh, cp, sp = cos(heading), sin(heading), cos(pitch), sin(pitch)
    u, fw, left = (sp * ch, sp * sh, cp), (cp * ch, cp * sh, -sp), (-sh, ch, 0.0)
    z0 = floor_z + f["hip_height"]

    def add(a, s, d):
        return tuple(a[k] + s * d[k] for k in range(3))

    out = [add((x, y, z0), a, u) for a in
           (0.0, 0.5 * torso, torso, torso + neck, torso + neck + 0.5 * f["head"])]
    for side, i in ((1.0, 4), (-1.0, 7)):
        az, el, eb = q[i], q[i + 1], q[i + 2]
        ca, sa = cos(az), side * sin(az)
        plane = tuple(ca * fw[k] + sa * left[k] for k in range(3))
        shoulder = add(out[2], side * 0.5 * f["shoulder_width"], left)
        upper = tuple(sin(el) * plane[k] - cos(el) * u[k] for k in range(3))
        fore = tuple(sin(el + eb) * plane[k] - cos(el + eb) * u[k] for k in range(3))
        elbow = add(shoulder, f["upper_arm"], upper)
        wrist = add(elbow, f["forearm"], fore)
        out += [shoulder, elbow, wrist, add(wrist, 0.5 * f["hand"], fore)]
    for side, i in ((1.0, 10), (-1.0, 12)):
        th, kn = q[i], q[i + 1]
        w = side * 0.5 * f["hip_width"]
        hip = (x - w * sh, y + w * ch, z0)
        st, ss = f["thigh"] * sin(th), f["shank"] * sin(th - kn)
        knee = (hip[0] + st * ch, hip[1] + st * sh, z0 - f["thigh"] * cos(th))
        ankle = (knee[0] + ss * ch, knee[1] + ss * sh, knee[2] - f["shank"] * cos(th - kn))
        out += [hip, knee, ankle]
    return out


def test_kernel_matches_the_python_kinematics():
    skeleton = Skeleton(1.75, FLOOR_Z)
    rng = np.random.default_rng(11)
    pairs = ((5, 6), (6, 7), (9, 10), (10, 11), (1, 2), (4, 4))
    for _ in range(50):
        pose, rate = random_pose(rng), rng.normal(size=POSE_SIZE)
        np.testing.assert_allclose(skeleton.keypoints(pose), oracle_keypoints(pose.tolist()),
                                   rtol=0, atol=1e-12)
        h = 1e-30
        kz = np.array(oracle_keypoints([complex(a, h * b) for a, b in zip(pose, rate)]))
        expected = np.array([(kz[i] + kz[j]) / 2 for i, j in pairs])
        points, velocities = skeleton.points_and_velocities(pose, rate)
        np.testing.assert_allclose(points, expected.real, rtol=0, atol=1e-12)
        np.testing.assert_allclose(velocities, expected.imag / h, rtol=0, atol=1e-12)
        motion = skeleton.motion(pose, rate)
        np.testing.assert_allclose(motion[1, :19], kz.imag / h, rtol=0, atol=1e-12)


# sum over GOLDEN_TIMES of pose * W[:, 0] and pose_dot * W[:, 1], W = normal(rng 12345), as the
# pure-Python scripts computed them before the kernels (which reproduce the poses bit for bit
# and the rates to 1 ulp: w ** 2 in CPython called libm pow, the kernel multiplies)
GOLDEN_TIMES = np.arange(0.0, 40.0, 0.02)
GOLDEN = [
    ("static", None, {}, 56.97636565177876, 0.0),
    ("walk_in_and_leave", None, {}, -184.21176445345543, -59.5097167790619),
    ("reach_into_workspace", None, {}, 70.91859391770701, -8.411328655997101),
    ("reach_into_workspace", None, {"arm": "left", "target": (0.6, 0.3, 0.1)},
     55.68228026198029, 4.041621109507263),
    ("random_walk", 0, {}, 57.45442771063391, -1.5075670403070607),
    ("random_walk", 1, {"n_terms": 7}, 55.02017822299976, 9.959847588863525),
]


@pytest.mark.parametrize("name,seed,params,pose_sum,rate_sum", GOLDEN)
def test_scripts_reproduce_the_recorded_trajectories(name, seed, params, pose_sum, rate_sum):
    w = np.random.default_rng(12345).normal(size=(len(GOLDEN_TIMES), 2, POSE_SIZE))
    script = make_script(name, None if seed is None else np.random.default_rng(seed), **params)
    out = np.array([np.stack(script(t)) for t in GOLDEN_TIMES])
    scale = np.abs(out * w).sum(axis=(0, 2))
    assert abs((out[:, 0] * w[:, 0]).sum() - pose_sum) <= 1e-12 * scale[0]
    assert abs((out[:, 1] * w[:, 1]).sum() - rate_sum) <= 1e-12 * max(scale[1], 1.0)


_TRAJECTORY = """
import hashlib, numpy as np
from dfgym.sim import Human, World
from dfgym.sim.human_scripts import FLOOR_Z, make_script
world = World(0.004)
human = Human(world, floor_z=FLOOR_Z)
digest = hashlib.sha256()
for name in ("walk_in_and_leave", "random_walk"):
    script = make_script(name, np.random.default_rng(5))
    for t in np.arange(0.0, 40.0, 0.1):
        pose, pose_dot = script(t)
        points, velocities = human.update(pose, pose_dot)
        for a in (pose, pose_dot, points, velocities, human.capsule_ends):
            digest.update(a.tobytes())
print(digest.hexdigest())
"""


def test_trajectories_are_bit_identical_across_processes():
    """Same seed, same bytes: in two fresh processes (code loaded from the cache) and here."""
    runs = {subprocess.run([sys.executable, "-c", _TRAJECTORY], capture_output=True, text=True,
                           check=True).stdout.split()[-1] for _ in range(2)}
    namespace: dict = {}
    with contextlib.redirect_stdout(io.StringIO()) as here:
        exec(_TRAJECTORY, namespace)
    namespace["world"].close()
    runs.add(here.getvalue().split()[-1])
    assert len(runs) == 1


@pytest.mark.parametrize("move", ["update", "set_pose"])
def test_capsule_ends_and_radii_are_the_bodies_in_pybullet(world, move):
    human = Human(world, height=1.68, floor_z=FLOOR_Z)
    assert human.capsule_ends.shape == (14, 2, 3) and human.capsule_radii.shape == (14,)
    assert human.capsule_ends.dtype == human.capsule_radii.dtype == np.float64
    assert human.capsule_ends.flags.c_contiguous
    ends_array = human.capsule_ends
    rng = np.random.default_rng(4)
    for _ in range(10):
        pose = random_pose(rng)
        if move == "update":
            human.update(pose, rng.normal(size=POSE_SIZE))
        else:
            human.set_pose(pose)
        assert human.capsule_ends is ends_array  # rewritten in place
        for n, body in enumerate(human.body_ids):
            centre, axis, length, radius = capsule(world, body)
            assert human.capsule_radii[n] == radius
            a, b = human.capsule_ends[n]
            pb = sorted((centre - 0.5 * length * axis, centre + 0.5 * length * axis),
                        key=lambda v: float(v @ (b - a)))
            np.testing.assert_allclose(a, pb[0], rtol=0, atol=1e-12)
            np.testing.assert_allclose(b, pb[1], rtol=0, atol=1e-12)
        kp = human.skeleton.keypoints(pose)
        np.testing.assert_array_equal(human.capsule_ends[BODY_NAMES.index("head")],
                                      [kp[KEYPOINT_INDEX["head_centre"]]] * 2)
        np.testing.assert_array_equal(human.capsule_ends[BODY_NAMES.index("left_forearm")],
                                      kp[[KEYPOINT_INDEX["left_elbow"],
                                          KEYPOINT_INDEX["left_wrist"]]])


def _assert_bodies_at(world: World, human: Human) -> None:
    """Every body in PyBullet sits on its capsule_ends (centre and axis)."""
    for n, body in enumerate(human.body_ids):
        centre, axis, length, _ = capsule(world, body)
        a, b = human.capsule_ends[n]
        np.testing.assert_allclose(centre, 0.5 * (a + b), rtol=0, atol=1e-12)
        if length:
            np.testing.assert_allclose(abs(axis @ (b - a)), length, rtol=1e-9)


def test_only_moved_bodies_are_reset_and_a_restored_world_gets_them_all(world, monkeypatch):
    human = Human(world, floor_z=FLOOR_Z)
    calls = []
    reset = human._reset
    monkeypatch.setattr(human, "_reset", lambda *args: (calls.append(args[0]), reset(*args)))
    pose = random_pose(np.random.default_rng(5))
    human.set_pose(pose)
    assert sorted(calls) == sorted(human.body_ids)  # every body moved
    calls.clear()
    human.set_pose(pose)
    assert calls == []  # nothing moved: no PyBullet call
    pose[POSE_NAMES.index("left_elbow")] += 0.3  # moves the left forearm and hand only
    human.set_pose(pose)
    assert sorted(calls) == sorted(human.body_ids[BODY_NAMES.index(name)] for name in ("left_forearm", "left_hand"))
    _assert_bodies_at(world, human)
    state = world.save_state()
    moved = pose.copy()
    moved[0] += 0.5
    human.set_pose(moved)
    world.restore_state(state)  # PyBullet's bodies are back where the state had them
    calls.clear()
    human.set_pose(moved)
    assert sorted(calls) == sorted(human.body_ids)  # placed again, all of them
    _assert_bodies_at(world, human)


def test_update_returns_the_points_and_their_velocities(world):
    human = Human(world, floor_z=FLOOR_Z)
    rng = np.random.default_rng(9)
    for _ in range(10):
        pose, rate = random_pose(rng), rng.normal(size=POSE_SIZE)
        points, velocities = human.update(pose, rate)
        expected = human.points_and_velocities(pose, rate)
        np.testing.assert_array_equal(points, expected[0])
        np.testing.assert_array_equal(velocities, expected[1])
        fd = (human.points(pose + FD_STEP * rate) - human.points(pose - FD_STEP * rate)) / (
            2 * FD_STEP)
        np.testing.assert_allclose(velocities, fd, atol=FD_ATOL)


def test_inputs_are_normalised_to_one_kernel_signature(world):
    human = Human(world, floor_z=FLOOR_Z)
    pose = random_pose(np.random.default_rng(2))
    readonly = pose.copy()
    readonly.flags.writeable = False
    strided = np.repeat(pose, 2)[::2]
    expected = human.update(pose, pose)
    for variant in (pose.tolist(), tuple(pose), readonly, strided):
        for got, want in zip(human.update(variant, variant), expected):
            np.testing.assert_array_equal(got, want)
    integers = np.arange(POSE_SIZE)
    np.testing.assert_array_equal(human.points(integers), human.points(integers * 1.0))
    for script in (make_script("walk_in_and_leave"), make_script("static")):
        script(3)
        script(np.float64(3.5))
    assert len(skeleton_module._motion.signatures) == 1
    assert len(_place_capsules.signatures) == 1
    assert len(human_scripts._walk_in_and_leave.signatures) == 1
    assert len(human_scripts._static.signatures) == 1


def test_non_finite_poses_name_the_argument(world):
    human = Human(world)
    bad = np.zeros(POSE_SIZE)
    bad[5] = np.inf
    with pytest.raises(ValueError, match="pose must be"):
        human.update(bad, np.zeros(POSE_SIZE))
    with pytest.raises(ValueError, match="pose_dot must be"):
        human.update(np.zeros(POSE_SIZE), bad)
    with pytest.raises(ValueError, match="pose must be"):
        human.set_pose([0.0] * 13 + [math.nan])
    with pytest.raises(ValueError, match="pose must be"):
        human.skeleton.keypoints(np.zeros(POSE_SIZE, dtype=bool))


# ------------------------------------------------------------ bodies out of the robot's reach
def _reaching_human_episode(steps=2500):
    """IRB140Cycle-v1 under PD with a human reaching into the workspace (in and out of the
    robot's reach, touching it): joint states and contact info of every step, and how many
    steps the bodies waited parked."""
    import gymnasium as gym

    import dfgym  # noqa: F401
    from dfgym.policies import make_policy

    env = gym.make("dfgym/IRB140Cycle-v1", human_script="reach_into_workspace")
    obs, _ = env.reset(seed=0)
    policy = make_policy("pd", env)
    rows, parked = [], 0
    for _ in range(steps):
        obs, _, _, _, info = env.step(policy.predict(obs)[0])
        rows.append([*obs["q"], *obs["qd"], info["contact_force_human"], info["contact_force"],
                     info["cost_collision"], info["min_distance"]])
        parked += env.unwrapped.human._parked
    env.close()
    return np.array(rows), parked


def test_parked_bodies_change_no_contact(monkeypatch):
    """Bodies parked while the robot cannot reach them: the same trajectory and contacts, bit
    for bit, as with every body placed every step (the contact reach made infinite)."""
    from dfgym.envs import core

    lazy, parked = _reaching_human_episode()
    monkeypatch.setattr(core, "CONTACT_MARGIN", math.inf)
    eager, never = _reaching_human_episode()
    assert (lazy[:, -4] > 0).sum() > 20 and parked > 500 and never == 0  # touching the human, parked in between
    np.testing.assert_array_equal(lazy, eager)


def test_far_human_waits_parked():
    """Out of the robot's reach the PyBullet bodies wait below the floor, the geometry stays
    exact; sync() (and rendering) puts them back."""
    import gymnasium as gym

    import dfgym  # noqa: F401
    from dfgym.sim.human import PARKED

    env = gym.make("dfgym/IRB140Reach-v1", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    env.step(np.zeros(6))
    assert env.surface_distance > env._contact_reach
    human, cid = env.human, env.world.id
    centres = 0.5 * (human.capsule_ends[:, 0] + human.capsule_ends[:, 1])
    parked = [p.getBasePositionAndOrientation(b, physicsClientId=cid)[0] for b in human.body_ids]
    np.testing.assert_allclose(parked, np.tile(PARKED, (len(parked), 1)))
    env.render()
    placed = [p.getBasePositionAndOrientation(b, physicsClientId=cid)[0] for b in human.body_ids]
    np.testing.assert_allclose(placed, centres, atol=1e-12)
    env.close()


def test_bodies_are_compliant_with_their_region_spring_constant():
    """ISO/TS 15066 contact stiffness: a ball resting on the head sinks by m g / k more for each
    extra m (k of skull/forehead, 150 N/mm; PyBullet keeps a constant offset of ~1e-5 m), and the
    contact carries m g."""
    from dfgym.iso15066 import REGIONS

    depths = []
    for mass in (10.0, 20.0):
        world = World(0.004)
        human = Human(world, floor_z=0.0)
        i = BODY_NAMES.index("head")
        top = human.capsule_ends[i, 0] + (0.0, 0.0, human.capsule_radii[i])
        ball = world.create_sphere(0.05, (top[0], top[1], top[2] + 0.051), mass=mass)
        for _ in range(500):
            world.step()
        contacts = p.getContactPoints(bodyA=ball, bodyB=human.body_ids[i], physicsClientId=world.id)
        assert sum(c[9] for c in contacts) == pytest.approx(mass * 9.81, rel=1e-6)
        depths.append(-min(c[8] for c in contacts))
        world.close()
    assert depths[1] - depths[0] == pytest.approx(10.0 * 9.81 / REGIONS["skull/forehead"].k, rel=1e-3)
