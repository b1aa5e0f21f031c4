"""Closed-form capsule distances (dfgym.distances) against brute force and PyBullet.

PyBullet's getClosestPoints is the oracle: for capsules and spheres it works on their segment
and point cores, so it is exact to rounding, and it never shares code with the kernel.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest

import dfgym
from dfgym.distances import min_surface_distance, segment_distance
from dfgym.models import load_robot
from dfgym.planar_scenarios import LINK_HALF_WIDTH
from dfgym.sim import World


def _brute_force(p0, p1, q0, q1, n=2001) -> float:
    """Distance of two segments by a dense grid on the first and the exact projection on the second."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    points = p0 + s * (p1 - p0)
    v = q1 - q0
    t = np.clip(((points - q0) @ v) / max(v @ v, 1e-300), 0.0, 1.0)[:, None]
    return float(np.linalg.norm(points - (q0 + t * v), axis=1).min())


@pytest.mark.parametrize("case", ["general", "parallel", "point-segment", "point-point", "crossing"])
def test_segment_distance_against_brute_force(case):
    rng = np.random.default_rng(["general", "parallel", "point-segment", "point-point", "crossing"].index(case))
    for _ in range(50):
        p0, p1, q0, q1 = rng.normal(size=(4, 3))
        if case == "parallel":
            q1 = q0 + rng.uniform(-2.0, 2.0) * (p1 - p0)
        elif case == "point-segment":
            p1 = p0.copy()
        elif case == "point-point":
            p1, q1 = p0.copy(), q0.copy()
        elif case == "crossing":
            q0, q1 = p0 + (p1 - p0) * 0.3 + 0.1 * rng.normal(size=3), p0 + (p1 - p0) * 0.6
        expected = _brute_force(p0, p1, q0, q1)
        got = segment_distance(p0, p1, q0, q1)
        # the grid on the first segment overestimates by at most (|u| / 2000)^2 / (2 d) or |u| / 2000
        assert got <= expected + 1e-12
        assert got == pytest.approx(expected, abs=np.linalg.norm(p1 - p0) / 2000.0 + 1e-12)


def _capsule_pose(a, b):
    """Centre, orientation (z along b - a) and length of a capsule between cap centres a and b."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length
    rotation_axis = np.cross([0.0, 0.0, 1.0], z)
    angle = np.arccos(np.clip(z[2], -1.0, 1.0))
    norm = np.linalg.norm(rotation_axis)
    q = (0.0, 0.0, 0.0, 1.0) if norm < 1e-12 else (*(np.sin(angle / 2) * rotation_axis / norm), np.cos(angle / 2))
    return (a + b) / 2, q, length


def test_capsules_against_pybullet():
    """Random capsules and spheres, apart and penetrating: equal to getClosestPoints to 1e-6 m."""
    world = World(timestep=0.004)
    rng = np.random.default_rng(7)
    try:
        for trial in range(30):
            robot = rng.normal(size=(3, 2, 3)) * 0.4
            robot_r = rng.uniform(0.02, 0.1, size=3)
            other = rng.normal(size=(4, 2, 3)) * 0.4 + [0.3, 0.0, 0.0]
            other[0, 1] = other[0, 0]  # a sphere
            other_r = rng.uniform(0.02, 0.15, size=4)
            body_a = []
            for (a, b), r in zip(robot, robot_r):
                centre, q, length = _capsule_pose(a, b)
                body_a.append(world.create_capsule(r, length, centre.tolist(), q))
            bodies_b = [world.create_sphere(other_r[0], other[0, 0].tolist())]
            for (a, b), r in zip(other[1:], other_r[1:]):
                centre, q, length = _capsule_pose(a, b)
                bodies_b.append(world.create_capsule(r, length, centre.tolist(), q))
            expected = min(world.min_distance(a, bodies_b, 10.0) for a in body_a)
            got = min_surface_distance(robot[:, 0], robot[:, 1], robot_r, other, other_r)
            assert got == pytest.approx(expected, abs=1e-6), trial
            for body in body_a + bodies_b:
                world.client.removeBody(body)
    finally:
        world.close()


def test_robot_capsules_lie_on_the_wire_model():
    """PyBullet's collision shapes of each arm are capsules whose axes are the wire-model
    segments of Pinocchio's model, with the radii RobotModel reads (one robot surface)."""
    for env_id, robot in (("dfgym/PlanarReach-v1", "planar2dof"), ("dfgym/IRB140Reach-v1", "irb140")):
        env = gym.make(env_id).unwrapped
        env.reset(seed=3)
        model = load_robot(robot)
        kin = model.kinematics(env.arm.state()[0])
        cid, body = env.world.id, env.arm.body
        found = []
        assert p.getCollisionShapeData(body, -1, physicsClientId=cid) == ()  # the base has none
        for link in env.arm.links[1:]:
            for shape in p.getCollisionShapeData(body, link, physicsClientId=cid):
                assert shape[2] == p.GEOM_CAPSULE, (robot, link)
                length, radius = shape[3][0], shape[3][1]
                state = p.getLinkState(body, link, computeForwardKinematics=1, physicsClientId=cid)
                # the shape's frame is given in the link's inertial frame
                centre, orn = p.multiplyTransforms(state[0], state[1], shape[5], shape[6])
                z = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
                ends = np.array([centre - 0.5 * length * z, centre + 0.5 * length * z])
                found.append((ends, radius))
        assert len(found) == model.n_segments
        for i in range(model.n_segments):
            segment = np.array([kin.a[i], kin.b[i]])
            matches = [r for ends, r in found
                       if min(np.abs(ends - segment).max(), np.abs(ends[::-1] - segment).max()) < 1e-6]
            assert matches == [pytest.approx(model.link_radii[i], abs=1e-9)], (robot, i)
        env.close()
    assert load_robot("planar2dof").link_radii.tolist() == [LINK_HALF_WIDTH, LINK_HALF_WIDTH]


@pytest.mark.parametrize("env_id", dfgym.ENV_IDS)
def test_env_min_distance_against_pybullet(env_id):
    """info["min_distance"] and surface_distance equal getClosestPoints on the env's own world
    along a random episode (the robot, the posts or the human moving)."""
    env = gym.make(env_id).unwrapped
    _, info = env.reset(seed=1)
    env.action_space.seed(1)
    # what min_distance measures to: the posts, or the human's bodies
    bodies = [b for b, kind in env.cell.contact_kinds.items() if kind == "human"] or list(env.cell.contact_kinds)
    cid = env.world.id
    checked = 0
    for step in range(400):
        if step % 20 == 0:
            env.cell.sync()  # bodies the robot cannot reach this step wait parked
            expected = env.world.min_distance(env.arm.body, bodies, 10.0)
            assert env.surface_distance == pytest.approx(expected, abs=1e-6), step
            assert info["min_distance"] == pytest.approx(min(expected, 1.0), abs=1e-6), step
            checked += 1
        _, _, terminated, _, info = env.step(env.action_space.sample())
        if terminated:
            break
    assert checked >= 5
    assert cid == env.world.id
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(a=np.zeros((2, 2))), "a"),
        (dict(b=np.zeros((3, 3))), "b"),
        (dict(radii=[-0.1, 0.1]), "radii"),
        (dict(ends=np.full((1, 2, 3), np.nan)), "ends"),
        (dict(other_radii=[0.1, 0.2]), "other_radii"),
        (dict(ends="x"), "ends"),
    ],
)
def test_bad_input_names_the_argument(kwargs, name):
    args = dict(a=np.zeros((2, 3)), b=np.ones((2, 3)), radii=[0.1, 0.1], ends=np.ones((1, 2, 3)), other_radii=[0.1])
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        min_surface_distance(**args)


def test_hand_placed_bodies_on_both_robots():
    """Distances worked out by hand, through the env's own path (info) on the planar arm and
    through the robot model's capsules on the IRB-140 at its zero pose."""
    from dfgym.planar_scenarios import PlanarScenario

    # planar arm straight along x (links on 0..1 and 1..2 m, radius 2 cm); a post of radius
    # 0.1 m centred 0.3 m off link 2 at x = 1.5: surface distance 0.3 - 0.02 - 0.1
    post = PlanarScenario(start_q=(0.0, 0.0), goal=(0.0, 1.5), obstacles=((1.5, 0.3, 0.1),))
    env = gym.make("dfgym/PlanarReach-v1", scenario=post, perturb=False)
    _, info = env.reset(seed=0)
    assert info["min_distance"] == pytest.approx(0.3 - 0.02 - 0.1, abs=1e-12)
    env.close()
    # IRB-140 at q = 0: the flange (tool0) at (0.515, 0, 0.712) ends the wrist capsule (radius
    # 0.035) on the x axis; a sphere of radius 0.05 0.2 m beyond it on that axis: 0.2 - 0.035 - 0.05
    model = load_robot("irb140")
    kin = model.kinematics(np.zeros(6))
    np.testing.assert_allclose(kin.b[-1], [0.515, 0.0, 0.712], atol=1e-12)
    sphere = np.array([[[0.715, 0.0, 0.712], [0.715, 0.0, 0.712]]])
    got = min_surface_distance(kin.a, kin.b, model.link_radii, sphere, [0.05])
    assert got == pytest.approx(0.2 - 0.035 - 0.05, abs=1e-12)
    # a capsule (radius 0.02) lying along y, 0.25 m above the forearm's axis at x = 0.38: the
    # forearm (joint_4 -> joint_5, radius 0.045) is 0.25 - 0.045 away, but the end of link 3's
    # fatter capsule (radius 0.08, ending at joint_4 = (0.309, 0, 0.712)) is nearer
    bar = np.array([[[0.38, -0.5, 0.962], [0.38, 0.5, 0.962]]])
    by_hand = min(0.25 - 0.045, math.hypot(0.38 - 0.309, 0.25) - 0.08) - 0.02
    assert by_hand < 0.25 - 0.045 - 0.02
    assert min_surface_distance(kin.a, kin.b, model.link_radii, bar, [0.02]) == pytest.approx(by_hand, abs=1e-12)
