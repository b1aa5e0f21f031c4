"""dfgym.sim.world against PyBullet itself and hand computations: saved states, client
life cycle, closest points, contact forces."""

from __future__ import annotations

import gc
import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
import pytest

from dfgym._assets import asset_path
from dfgym.sim.world import GRAVITY, World

DT = 1.0 / 240.0


def box_world() -> tuple[World, int, int]:
    """A static floor slab and a 1 kg tilted box above it."""
    world = World(DT)
    floor = world.create_box((1.0, 1.0, 0.05), (0.0, 0.0, -0.05))
    box = world.create_box((0.05, 0.08, 0.03), (0.0, 0.0, 0.3),
                           p.getQuaternionFromEuler((0.3, 0.2, 0.1)), mass=1.0)
    return world, floor, box


def trajectory(world: World, body: int, steps: int) -> np.ndarray:
    out = []
    for _ in range(steps):
        world.step()
        pos, orn = world.client.getBasePositionAndOrientation(body)
        lin, ang = world.client.getBaseVelocity(body)
        out.append(pos + orn + lin + ang)
    return np.array(out)


def test_restore_gives_bit_identical_trajectories_with_contacts():
    world, _, box = box_world()
    trajectory(world, box, 100)  # the box has landed: contacts are active
    state = world.save_state()
    first = trajectory(world, box, 300)
    world.restore_state(state)
    second = trajectory(world, box, 300)
    # an intervening episode with a different push, then restore again
    world.restore_state(state)
    world.client.applyExternalForce(box, -1, (30.0, -10.0, 40.0), (0.0, 0.0, 0.3), p.WORLD_FRAME)
    trajectory(world, box, 500)
    world.restore_state(state)
    third = trajectory(world, box, 300)
    world.close()
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, third)


def test_box_actually_falls_and_two_worlds_agree():
    w1, _, b1 = box_world()
    w2, _, b2 = box_world()
    t1, t2 = trajectory(w1, b1, 240), trajectory(w2, b2, 240)
    w1.close()
    w2.close()
    np.testing.assert_array_equal(t1, t2)
    assert t1[0, 2] > 0.25 and t1[-1, 2] < 0.06  # it fell onto the slab


def test_settings():
    world = World(0.004)
    params = world.client.getPhysicsEngineParameters()
    assert params["fixedTimeStep"] == 0.004
    assert params["numSubSteps"] == 0
    assert (params["gravityAccelerationX"], params["gravityAccelerationY"],
            params["gravityAccelerationZ"]) == GRAVITY
    world.close()


def test_close_is_idempotent():
    world = World(DT)
    cid = world.id
    assert p.isConnected(physicsClientId=cid)
    world.close()
    world.close()
    assert not world.connected
    assert not p.isConnected(physicsClientId=cid)


def test_garbage_collected_world_disconnects():
    world = World(DT)
    world.create_sphere(0.1, (0.0, 0.0, 1.0), mass=1.0)
    cid = world.id
    del world
    gc.collect()
    assert not p.isConnected(physicsClientId=cid)


def test_many_worlds_leave_no_connected_client():
    ids = set()
    for i in range(200):
        world = World(DT)
        ids.add(world.id)
        world.create_box((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
        if i % 2:
            world.close()
        del world  # the others are disconnected by garbage collection
    gc.collect()
    assert not any(p.isConnected(physicsClientId=i) for i in ids)


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="timestep"):
        World(0.0)
    world = World(DT)
    with pytest.raises(ValueError, match="radius"):
        world.create_sphere(-0.1, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="length"):
        world.create_capsule(0.1, 0.0, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="half_extents"):
        world.create_box((0.1, math.nan, 0.1), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="mass"):
        world.create_box((0.1, 0.1, 0.1), (0.0, 0.0, 0.0), mass=-1.0)
    world.close()


def test_load_urdf_uses_the_file_inertias():
    world = World(DT)
    path = asset_path("irb140.urdf")
    robot = world.load_urdf(path)
    links = ET.parse(path).getroot().findall("link")
    inertias = {link.get("name"): link.find("inertial/inertia") for link in links}
    for j in range(world.client.getNumJoints(robot)):
        name = world.client.getJointInfo(robot, j)[12].decode()
        inertia = inertias.get(name)
        if inertia is None:
            continue
        expected = [float(inertia.get(k)) for k in ("ixx", "iyy", "izz")]
        np.testing.assert_allclose(world.client.getDynamicsInfo(robot, j)[2], expected, rtol=1e-12)
    world.close()


def test_min_distance_between_spheres_by_hand():
    world = World(DT)
    a = world.create_sphere(0.1, (0.0, 0.0, 1.0))
    b = world.create_sphere(0.2, (1.0, 0.0, 1.0))
    c = world.create_sphere(0.05, (0.0, 0.5, 1.3))
    d_ab = 1.0 - 0.3
    d_ac = math.hypot(0.5, 0.3) - 0.15
    assert world.min_distance(a, [b], 2.0) == pytest.approx(d_ab, abs=1e-9)
    assert world.min_distance(a, [b, c], 2.0) == pytest.approx(d_ac, abs=1e-9)
    assert world.min_distance(a, [b, c], 0.3) == 0.3  # nothing that close
    assert world.min_distance(a, [], 0.3) == 0.3
    world.client.resetBasePositionAndOrientation(c, (0.0, 0.1, 1.0), (0.0, 0.0, 0.0, 1.0))
    assert world.min_distance(a, [b, c], 2.0) == pytest.approx(0.1 - 0.15, abs=1e-9)
    world.close()


def test_contact_force_of_a_resting_box_is_its_weight():
    world = World(DT)
    base = world.create_box((0.3, 0.3, 0.1), (0.0, 0.0, 0.1))
    mass, half = 2.0, (0.1, 0.1, 0.05)
    box = world.create_box(half, (0.0, 0.0, 0.2 + half[2] + 1e-3), mass=mass)
    assert world.contact_force(box, base).total == 0.0  # before any step: no contacts
    for _ in range(480):
        world.step()
    reading = world.contact_force(box, base)
    assert reading.total > 0.0
    assert reading.total == pytest.approx(mass * 9.81, rel=0.01)
    assert reading.forces.sum() == reading.total
    assert reading.positions.shape == (len(reading.forces), 3)
    np.testing.assert_allclose(reading.positions[:, 2], 0.2, atol=2e-3)  # bottom face of the box
    assert set(reading.bodies.tolist()) == {base}
    assert world.contact_force(box).total == pytest.approx(reading.total)  # any body: the same
    empty = world.contact_force(base, box + 100)
    assert empty.total == 0.0 and empty.positions.shape == (0, 3)
    world.close()


def test_cylinder_marker_and_render():
    world = World(DT)
    cylinder = world.create_cylinder(0.1, 0.4, (0.0, 0.0, 0.2), rgba=(1.0, 0.0, 0.0, 1.0))
    shape = world.client.getCollisionShapeData(cylinder, -1)[0]
    assert shape[2] == p.GEOM_CYLINDER and shape[3][:2] == pytest.approx((0.4, 0.1))
    marker = world.create_marker(0.05, (1.0, 0.0, 0.2))
    assert world.client.getCollisionShapeData(marker, -1) == ()  # nothing to collide with
    probe = world.create_sphere(0.04, (1.0, 0.0, 0.2))
    assert world.min_distance(probe, [marker], 1.0) == 1.0
    image = world.render(target=(0.0, 0.0, 0.2), distance=1.5, yaw=0.0, pitch=-10.0,
                         width=64, height=48)
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8
    red = (image[..., 0] > 100) & (image[..., 1] < 60) & (image[..., 2] < 60)
    rows, cols = np.nonzero(red)
    # 48 px span 2 * 1.5 m * tan(30 deg) = 1.73 m: the cylinder is 5.5 px wide, 11 px tall
    assert 4 <= np.ptp(cols) + 1 <= 7 and 10 <= np.ptp(rows) + 1 <= 14
    assert abs(cols.mean() - 31.5) < 2.0
    world.close()
