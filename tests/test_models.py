"""dfgym.models against independent computations: eq 16 in closed form, finite
differences, PyBullet, and the IRB-140 data sheet."""

from __future__ import annotations

import pickle

import numpy as np
import pybullet as p
import pytest
from scipy.optimize import minimize

from dfgym.models import KinematicsResult, RobotModel, load_robot
from dfgym.robots import ROBOTS

N_SAMPLES = 10
FD_STEP = 1e-6
# getLinkState's positions and orientations are single precision: 2 m x 2^-23 is 2.4e-7.
FLOAT32_ATOL = 3e-7


def random_configurations(robot: RobotModel, seed: int, n: int = N_SAMPLES) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.q_lower, robot.q_upper, size=(n, robot.nq))


def central_difference(f, q: np.ndarray, h: float = FD_STEP) -> np.ndarray:
    """d f / d q, stacked on a last axis of size n."""
    cols = []
    for j in range(q.size):
        e = np.zeros_like(q)
        e[j] = h
        cols.append((f(q + e) - f(q - e)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.fixture(params=tuple(ROBOTS))
def robot(request) -> RobotModel:
    return load_robot(request.param)


# ---------------------------------------------------------------- planar arm, eq 16


@pytest.fixture
def planar() -> RobotModel:
    return load_robot("planar2dof")


def test_planar_mass_matrix_is_corrected_eq16(planar):
    for q in random_configurations(planar, seed=1):
        c2 = np.cos(q[1])
        expected = np.array([[5 / 3 + c2, 1 / 3 + 0.5 * c2], [1 / 3 + 0.5 * c2, 1 / 3]])
        np.testing.assert_allclose(planar.mass_matrix(q), expected, rtol=0, atol=1e-12)


def test_planar_coriolis_is_eq16(planar):
    rng = np.random.default_rng(2)
    for q in random_configurations(planar, seed=3):
        qd = rng.normal(size=2)
        s2 = np.sin(q[1])
        expected = np.array(
            [[-0.5 * s2 * qd[1], -0.5 * s2 * (qd[0] + qd[1])], [0.5 * s2 * qd[0], 0.0]]
        )
        np.testing.assert_allclose(planar.coriolis(q, qd), expected, rtol=0, atol=1e-12)


def test_planar_gravity_is_zero_in_the_horizontal_plane(planar):
    for q in random_configurations(planar, seed=4):
        np.testing.assert_allclose(planar.gravity(q), 0.0, rtol=0, atol=1e-12)


def test_planar_forward_kinematics_closed_form(planar):
    for q in random_configurations(planar, seed=5):
        k = planar.kinematics(q)
        elbow = [np.cos(q[0]), np.sin(q[0]), 0.0]
        tip = [elbow[0] + np.cos(q[0] + q[1]), elbow[1] + np.sin(q[0] + q[1]), 0.0]
        np.testing.assert_allclose(k.a, [[0, 0, 0], elbow], atol=1e-12)
        np.testing.assert_allclose(k.b, [elbow, tip], atol=1e-12)
        np.testing.assert_allclose(k.ee_position, tip, atol=1e-12)


def test_planar_limits(planar):
    np.testing.assert_allclose(planar.q_lower, [-np.pi, -2.9])
    np.testing.assert_allclose(planar.q_upper, [np.pi, 2.9])
    np.testing.assert_allclose(planar.qd_max, [10, 10])
    np.testing.assert_allclose(planar.effort_max, [50, 50])


# ---------------------------------------------------------------- both robots


def test_mass_matrix_is_symmetric_positive_definite(robot):
    for q in random_configurations(robot, seed=6):
        b = robot.mass_matrix(q)
        np.testing.assert_array_equal(b, b.T)
        assert np.linalg.eigvalsh(b).min() > 0


def test_bdot_minus_2h_is_skew_symmetric(robot):
    """Proposition 3.2, with dB/dt from central differences along q + t qd."""
    rng = np.random.default_rng(7)
    for q in random_configurations(robot, seed=8):
        qd = rng.normal(size=robot.nq)
        h = 1e-6
        bdot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
        n = bdot - 2 * robot.coriolis(q, qd)
        np.testing.assert_allclose(n + n.T, 0.0, rtol=0, atol=1e-7)


def test_segment_jacobians_match_finite_differences(robot):
    for q in random_configurations(robot, seed=9):
        ja, jb = robot.segment_jacobians(q)
        np.testing.assert_allclose(ja, central_difference(lambda x: robot.segments(x)[0], q), atol=1e-8)
        np.testing.assert_allclose(jb, central_difference(lambda x: robot.segments(x)[1], q), atol=1e-8)


def test_ee_jacobian_matches_finite_differences(robot):
    for q in random_configurations(robot, seed=10):
        jac = robot.ee_jacobian(q)
        np.testing.assert_allclose(
            jac[:3], central_difference(lambda x: robot.ee_pose(x)[0], q), atol=1e-8
        )
        rot = robot.ee_pose(q)[1]
        rdot = central_difference(lambda x: robot.ee_pose(x)[1], q)  # (3, 3, n)
        for j in range(robot.nq):
            s = rdot[:, :, j] @ rot.T  # skew(omega_j), world axes
            np.testing.assert_allclose(s + s.T, 0.0, atol=1e-8)
            omega = np.array([s[2, 1], s[0, 2], s[1, 0]])
            np.testing.assert_allclose(jac[3:, j], omega, atol=1e-8)


def test_kinematics_agrees_with_the_individual_methods(robot):
    q = random_configurations(robot, seed=11, n=1)[0]
    k = robot.kinematics(q)
    assert isinstance(k, KinematicsResult)
    a, b = robot.segments(q)
    ja, jb = robot.segment_jacobians(q)
    pos, rot = robot.ee_pose(q)
    np.testing.assert_array_equal(k.a, a)
    np.testing.assert_array_equal(k.jb, jb)
    np.testing.assert_array_equal(k.ee_rotation, rot)
    np.testing.assert_array_equal(k.ee_jacobian, robot.ee_jacobian(q))
    # the wire model is a connected polyline ending at the end effector
    np.testing.assert_array_equal(k.b[:-1], k.a[1:])
    np.testing.assert_array_equal(k.b[-1], pos)
    assert k.a.shape == (robot.n_segments, 3)
    assert k.ja.shape == (robot.n_segments, 3, robot.nq)
    assert np.linalg.norm(k.b - k.a, axis=1).min() > 1e-3


def test_results_are_not_overwritten_by_later_calls(robot):
    q1, q2 = random_configurations(robot, seed=12, n=2)
    k = robot.kinematics(q1)
    saved = {f: getattr(k, f).copy() for f in KinematicsResult._fields}
    b = robot.mass_matrix(q1)
    b_saved = b.copy()
    robot.kinematics(q2)
    robot.mass_matrix(q2)
    robot.coriolis(q2, q1)
    for f, v in saved.items():
        np.testing.assert_array_equal(getattr(k, f), v)
    np.testing.assert_array_equal(b, b_saved)
    # the same q again (bit for bit) returns the latest result; after another q, a new one
    k2 = robot.kinematics(q2)
    assert robot.kinematics(q2.copy()) is k2
    again = robot.kinematics(q1)
    assert again is not k
    for f, v in saved.items():
        np.testing.assert_array_equal(getattr(again, f), v)


def test_two_models_share_no_state(robot):
    other = load_robot(robot.name)
    q1, q2 = random_configurations(robot, seed=13, n=2)
    expected = robot.kinematics(q1).jb.copy()
    other.kinematics(q2)
    np.testing.assert_array_equal(robot.kinematics(q1).jb, expected)
    assert other.model is not robot.model


def test_pickle_round_trip(robot):
    clone = pickle.loads(pickle.dumps(robot))
    q = random_configurations(robot, seed=14, n=1)[0]
    assert clone.segment_frames == robot.segment_frames
    np.testing.assert_array_equal(clone.kinematics(q).ja, robot.kinematics(q).ja)
    np.testing.assert_array_equal(clone.mass_matrix(q), robot.mass_matrix(q))


# ---------------------------------------------------------------- PyBullet agreement


@pytest.fixture
def bullet(robot):
    """(client, body, link index by name) with the robot's URDF loaded in a DIRECT client."""
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(
            str(robot.urdf_path),
            useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        links = {}
        for i in range(p.getNumJoints(body, physicsClientId=client)):
            links[p.getJointInfo(body, i, physicsClientId=client)[12].decode()] = i
        yield client, body, links
    finally:
        p.disconnect(client)


def _link_frame(client: int, body: int, link: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World position and rotation of the URDF link frame (getLinkState reports them in single
    precision), and the link origin in the link's centre-of-mass frame, which is where
    calculateJacobian takes its point."""
    state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
    pos, rot = np.array(state[4]), np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    com_pos, com_orn = p.getDynamicsInfo(body, link, physicsClientId=client)[3:5]
    com_rot = np.array(p.getMatrixFromQuaternion(com_orn)).reshape(3, 3)
    return pos, rot, -com_rot.T @ np.array(com_pos)


def test_pybullet_agrees_on_kinematics_mass_matrix_and_jacobian(robot, bullet):
    client, body, links = bullet
    ee_link = links[robot.ee_frame]
    child_link = {
        p.getJointInfo(body, i, physicsClientId=client)[1].decode(): i for i in links.values()
    }  # joint name -> index of its child link (PyBullet numbers links by their joint)
    zeros = [0.0] * robot.nq
    rng = np.random.default_rng(16)
    for q in random_configurations(robot, seed=15):
        for j in range(robot.nq):
            p.resetJointState(body, j, q[j], physicsClientId=client)
        k = robot.kinematics(q)
        for (start, _), a in zip(robot.segment_frames, k.a):
            pos = _link_frame(client, body, child_link[start])[0]
            np.testing.assert_allclose(pos, a, rtol=0, atol=FLOAT32_ATOL)
        pos, rot, offset = _link_frame(client, body, ee_link)
        np.testing.assert_allclose(pos, k.ee_position, rtol=0, atol=FLOAT32_ATOL)
        np.testing.assert_allclose(rot, k.ee_rotation, rtol=0, atol=FLOAT32_ATOL)

        lin, ang = p.calculateJacobian(
            body, ee_link, offset.tolist(), q.tolist(), zeros, zeros, physicsClientId=client
        )
        np.testing.assert_allclose(np.vstack([lin, ang]), k.ee_jacobian, rtol=0, atol=1e-12)
        b = np.array(p.calculateMassMatrix(body, q.tolist(), physicsClientId=client))
        np.testing.assert_allclose(b, robot.mass_matrix(q), rtol=0, atol=1e-12)
        qd = rng.normal(size=robot.nq)
        assert robot.kinetic_energy(q, qd) == pytest.approx(0.5 * qd @ b @ qd, rel=1e-12, abs=1e-12)


# ---------------------------------------------------------------- IRB-140 data sheet


@pytest.fixture
def irb() -> RobotModel:
    return load_robot("irb140")


def _wrist_centre(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    starts = [s for s, _ in robot.segment_frames]
    return robot.segments(q)[0][starts.index("joint_5")]


def test_irb140_zero_pose(irb):
    q = np.zeros(6)
    np.testing.assert_allclose(_wrist_centre(irb, q), [0.450, 0, 0.712], atol=1e-12)
    pos, rot = irb.ee_pose(q)
    np.testing.assert_allclose(pos, [0.515, 0, 0.712], atol=1e-12)
    # ROS-Industrial tool0: z out of the flange (world +x), x down
    np.testing.assert_allclose(rot, [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-12)


def test_irb140_reach_is_810_mm(irb):
    """ABB's 0.81 m reach: the largest horizontal distance of the wrist centre (joint_5
    origin) from the joint_1 axis over the joint limits. The wrist centre depends on
    q2, q3 only (q1 turns it about the axis), so maximise over those, within the limits,
    from the best point of a coarse grid; the optimum is the arm stretched horizontally
    forward, q2 = pi/2, q3 = -pi/2: 0.070 + 0.360 + (0.239 + 0.141) = 0.810 m."""

    def horizontal(x: np.ndarray) -> float:
        w = _wrist_centre(irb, np.array([0.0, x[0], x[1], 0.0, 0.0, 0.0]))
        return float(np.hypot(w[0], w[1]))

    bounds = list(zip(irb.q_lower[1:3], irb.q_upper[1:3]))
    grid = [
        (q2, q3)
        for q2 in np.linspace(*bounds[0], 36)
        for q3 in np.linspace(*bounds[1], 50)
    ]
    start = max(grid, key=horizontal)
    best = minimize(lambda x: -horizontal(x), start, bounds=bounds, method="L-BFGS-B")
    reach = -best.fun
    assert abs(reach - 0.81) < 1e-3
    np.testing.assert_allclose(best.x, [np.pi / 2, -np.pi / 2], atol=1e-2)
    assert horizontal(np.array([np.pi / 2, -np.pi / 2])) == pytest.approx(0.81, abs=1e-12)


def test_irb140_limits_from_the_data_sheet(irb):
    np.testing.assert_allclose(irb.q_lower, [-3.1416, -1.5708, -4.0143, -3.4907, -2.0071, -6.9813])
    np.testing.assert_allclose(irb.q_upper, [3.1416, 1.9199, 0.8727, 3.4907, 2.0071, 6.9813])
    np.testing.assert_allclose(irb.qd_max, [3.4907, 3.4907, 4.5379, 6.2832, 6.2832, 7.854])
    masses = [inertia.mass for inertia in irb.model.inertias[1:]]
    np.testing.assert_allclose(masses, [34.56, 15.99, 16.98, 3.74, 0.30, 0.055])


@pytest.fixture
def panda() -> RobotModel:
    return load_robot("franka_panda")


def _modified_dh(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """Craig's modified DH transform: Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d)."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st, 0.0, a], [st * ca, ct * ca, -sa, -d * sa], [st * sa, ct * sa, ca, d * ca],
                     [0.0, 0.0, 0.0, 1.0]])


def test_franka_kinematics_is_franka_s_dh_table(panda):
    """REFERENCE.md's modified DH parameters, the flange 0.107 m beyond joint 7, and the
    Franka Hand's TCP 0.1034 m beyond the flange, turned -pi/4 about its z axis."""
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    alpha = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]
    tcp = _modified_dh(0.0, 0.107 + 0.1034, 0.0, -np.pi / 4)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(panda.q_lower, panda.q_upper)
        pose = np.eye(4)
        for i in range(7):
            pose = pose @ _modified_dh(a[i], d[i], alpha[i], q[i])
        pose = pose @ tcp
        position, rotation = panda.ee_pose(q)
        np.testing.assert_allclose(position, pose[:3, 3], atol=1e-12)
        np.testing.assert_allclose(rotation, pose[:3, :3], atol=1e-12)
    # the wire model starts at the base: the column, then the arm
    assert panda.segment_frames[0] == ("panda_joint1", "panda_joint2")
    np.testing.assert_allclose(panda.segments(np.zeros(7))[1][0], [0, 0, 0.333], atol=1e-12)


def test_franka_limits_from_franka_s_specification(panda):
    np.testing.assert_allclose(panda.q_lower, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    np.testing.assert_allclose(panda.q_upper, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    np.testing.assert_allclose(panda.qd_max, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(panda.effort_max, [87.0] * 4 + [12.0] * 3)
    mass = sum(inertia.mass for inertia in panda.model.inertias[1:])
    assert 14.0 < mass < 18.0  # the moving links and the hand (franka_description: 14.5 kg)


# ---------------------------------------------------------------- input validation


def test_unknown_robot_lists_the_known_ones():
    with pytest.raises(ValueError, match="franka_panda, irb140, planar2dof"):
        load_robot("ur5")


@pytest.mark.parametrize(
    "bad", [np.zeros(5), np.zeros((6, 1)), [0, 0, np.nan, 0, 0, 0], [np.inf] * 6]
)
def test_bad_q_raises_naming_q(irb, bad):
    for method in (irb.kinematics, irb.segments, irb.mass_matrix, irb.gravity):
        with pytest.raises(ValueError, match=r"^q must .*(\(6,\)|finite)"):
            method(bad)
    with pytest.raises(ValueError, match=r"^q must"):
        irb.coriolis(bad, np.zeros(6))


def test_bad_qd_raises_naming_qd(irb):
    for method in (irb.coriolis, irb.kinetic_energy):
        with pytest.raises(ValueError, match=r"^qd must have shape \(6,\)"):
            method(np.zeros(6), np.zeros(3))
        with pytest.raises(ValueError, match=r"^qd must be finite"):
            method(np.zeros(6), [np.nan] * 6)


@pytest.mark.parametrize("name", [n for n, s in ROBOTS.items() if s.control_mode == "torque" and "k_d" in s.controller])
def test_default_damping_is_stable_under_the_held_torque(name):
    """The torque is held over a control period: K_D damps without instability only while
    dt max eig(B(q)^-1 K_D) < 2; the defaults keep a margin over random configurations."""
    from scipy.linalg import eigh

    from dfgym.policies.base import damping_matrix

    spec = ROBOTS[name]
    model = load_robot(name)
    k_d = damping_matrix(spec.controller["k_d"], model.nq)
    rng = np.random.default_rng(0)
    worst = max(eigh(k_d, model.mass_matrix(rng.uniform(model.q_lower, model.q_upper)), eigvals_only=True).max()
                for _ in range(2000))
    print(f"\n{name}: control_dt max eig(B^-1 K_D) = {spec.control_dt * worst:.3f}")
    assert spec.control_dt * worst < 1.2
