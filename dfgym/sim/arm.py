"""A robot of :mod:`dfgym.models` simulated in PyBullet, driven by torques or by joint references.

Every PyBullet query about the robot (joint states, contacts, the wrist sensor, link states,
contact Jacobians) is a method here, so that the envs and the recorder need no PyBullet calls.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from dfgym._jit import njit
from dfgym.models import RobotModel


class SimArm:
    """The URDF of ``model`` in a PyBullet client, its joints matched to the model's by name.

    ``control_mode="torque"``: the default velocity motors are switched off and
    :meth:`apply_torque` drives the joints (no joint or link damping, so the motion is eq 8).
    ``control_mode="position"``: PyBullet's joint position/velocity loops track the references
    given to :meth:`apply_reference` (the inner loops of Fig. 4), or integrated from a
    joint-acceleration reference by :meth:`apply_acceleration`. ``sensor_link``: the first
    link of the wrist force/torque sensor's side (:meth:`wrench`), or None.
    """

    def __init__(self, client_id: int, model: RobotModel, control_mode: str,
                 position_gain: float = 0.5, velocity_gain: float = 1.0,
                 sensor_link: str | None = None) -> None:
        if control_mode not in ("torque", "position"):
            raise ValueError(f"control_mode must be 'torque' or 'position', got {control_mode!r}")
        self.model = model
        self.control_mode = control_mode
        self._cid = client_id
        self.body = p.loadURDF(
            str(model.urdf_path), useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client_id,
        )
        infos = [p.getJointInfo(self.body, j, physicsClientId=client_id)
                 for j in range(p.getNumJoints(self.body, physicsClientId=client_id))]
        by_name = {info[1].decode(): j for j, info in enumerate(infos)}
        self.joints = [by_name[name] for name in model.joint_names]
        self.links = list(range(-1, len(infos)))
        # PyBullet link -> how many of the model's joints move it
        self._moved_by = {j: model.moving_joints(info[12].decode()) for j, info in enumerate(infos)}
        self.sensor_links: set[int] = set()
        if sensor_link is not None:
            link_names = {info[12].decode(): j for j, info in enumerate(infos)}
            if sensor_link not in link_names:
                raise ValueError(f"sensor_link {sensor_link!r} is not a link of {model.urdf_path}")
            self.sensor_index = link_names[sensor_link]
            self.sensor_links = {j for j in self.links if j >= self.sensor_index}
        # Bullet keeps one speed cap per multibody (the last one set), so all joints share it.
        self.velocity_cap = np.full(model.nq, self.VELOCITY_CAP_FACTOR * model.qd_max.max())
        for link in self.links:
            p.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=0.0, physicsClientId=client_id)
        for link in self.links[1:]:
            p.changeVisualShape(self.body, link, rgbaColor=self.COLOR, physicsClientId=client_id)
        for joint, cap in zip(self.joints, self.velocity_cap):
            p.changeDynamics(self.body, joint, maxJointVelocity=cap, physicsClientId=client_id)
        n = model.nq
        # PyBullet reads lists several times faster than NumPy arrays
        self._forces = model.effort_max.tolist()
        self._position_gains = [float(position_gain)] * n
        self._velocity_gains = [float(velocity_gain)] * n
        self._torque = [0.0] * n
        self.q_ref, self.qd_ref = np.zeros(n), np.zeros(n)
        if control_mode == "torque":
            p.setJointMotorControlArray(self.body, self.joints, p.VELOCITY_CONTROL,
                                        forces=[0.0] * n, physicsClientId=client_id)

    COLOR = (0.95, 0.55, 0.1, 1.0)
    VELOCITY_CAP_FACTOR = 2.0
    """PyBullet clamps every joint speed at this multiple of the model's largest velocity limit."""

    @property
    def has_sensor(self) -> bool:
        """Whether the arm has a wrist force/torque sensor (:meth:`wrench`)."""
        return bool(self.sensor_links)

    # ------------------------------------------------------------------ state and commands
    def reset(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Teleport the joints to (q, qd); in position mode the references become (q, qd)."""
        for j, qj, qdj in zip(self.joints, q, qd):
            p.resetJointState(self.body, j, qj, qdj, physicsClientId=self._cid)
        if self.control_mode == "position":
            self.q_ref, self.qd_ref = np.array(q, dtype=np.float64), np.array(qd, dtype=np.float64)
            self.apply_reference(self.q_ref, self.qd_ref)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions and velocities (n,) each."""
        states = p.getJointStates(self.body, self.joints, physicsClientId=self._cid)
        q = np.array([s[0] for s in states])
        qd = np.array([s[1] for s in states])
        return q, qd

    def apply_torque(self, torque: np.ndarray) -> None:
        """Joint torques (N m), held until the next call (see :meth:`before_step`)."""
        self._torque = torque.tolist()

    def before_step(self) -> None:
        """Send the held torque: PyBullet applies a TORQUE_CONTROL command for one step only."""
        if self.control_mode == "torque":
            p.setJointMotorControlArray(self.body, self.joints, p.TORQUE_CONTROL,
                                        forces=self._torque, physicsClientId=self._cid)

    def apply_reference(self, q_ref: np.ndarray, qd_ref: np.ndarray) -> None:
        """Position and velocity references for PyBullet's joint loops."""
        p.setJointMotorControlArray(
            self.body, self.joints, p.POSITION_CONTROL, targetPositions=q_ref.tolist(),
            targetVelocities=qd_ref.tolist(), forces=self._forces, positionGains=self._position_gains,
            velocityGains=self._velocity_gains, physicsClientId=self._cid,
        )

    def apply_acceleration(self, qdd_ref: np.ndarray, dt: float) -> None:
        """Integrate a joint-acceleration reference (rad/s^2, C-contiguous float64) over ``dt``
        into :attr:`q_ref` and :attr:`qd_ref` (Fig. 4) and track them."""
        model = self.model
        _integrate_reference(self.q_ref, self.qd_ref, qdd_ref, dt, model.qd_max, model.q_lower, model.q_upper)
        self.apply_reference(self.q_ref, self.qd_ref)

    # ------------------------------------------------------------------ queries
    def contacts(self) -> tuple:
        """PyBullet's contact points on the robot at the last step (getContactPoints tuples)."""
        return p.getContactPoints(bodyA=self.body, physicsClientId=self._cid)

    def wrench(self, contacts, limit: np.ndarray) -> np.ndarray:
        """Wrist sensor reading (6,): force and torque about the sensor link's origin, world
        axes, of the ``contacts`` on the sensor's side (gravity-free, as a biased sensor),
        saturated at +-``limit`` (6,). PyBullet finds the contacts at the start of its step,
        before integrating: their points, and the origin taken here (its cached link frame),
        are those of that configuration."""
        wrench = np.zeros(6)
        rows = [_contact_row(0, c) for c in contacts if c[3] in self.sensor_links]
        if rows:
            flange = p.getLinkState(self.body, self.sensor_index, physicsClientId=self._cid)[4]
            _add_contact_wrench(np.array(rows), np.array(flange), limit, wrench)
        return wrench

    def link_states(self) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Link index -> (centre of mass, its linear velocity, angular velocity), world frame,
        at the current joint state."""
        # computeForwardKinematics: without it PyBullet returns the link poses (and the COM
        # velocities derived from them) of the previous step
        links = self.links[1:]
        states = p.getLinkStates(self.body, links, computeLinkVelocity=1, computeForwardKinematics=1,
                                 physicsClientId=self._cid)
        return {link: (np.asarray(s[0]), np.asarray(s[6]), np.asarray(s[7])) for link, s in zip(links, states)}

    def contact_torque(self, q: np.ndarray, contacts: tuple | None = None) -> np.ndarray:
        """T_ext (n,), model joint order: the sum over the contact points on the robot's links
        of J_p(q)^T f, f the normal plus friction force on the robot and J_p the point Jacobian
        from Pinocchio's world joint Jacobians (:class:`dfgym.models.KinematicsResult`).
        ``contacts``: :meth:`contacts` at this state, if already queried."""
        torque = np.zeros(self.model.nq)
        rows = [_contact_row(self._moved_by[c[3]], c) for c in (self.contacts() if contacts is None else contacts)
                if c[2] != self.body and c[3] != -1]  # the fixed base takes no joint torque
        if rows:
            _add_contact_torques(self.model.kinematics(q).joint_jacobians, np.array(rows), torque)
        return torque


def _contact_row(k: int, c) -> tuple:
    """The row (k, p (3), f_n, n (3), f_1, d_1 (3), f_2, d_2 (3)) of PyBullet contact point ``c``
    on the robot (p on the robot, n the normal on the other body, f_1, f_2 the frictions along
    d_1, d_2), k the number of the model's joints that move its link."""
    return (k, *c[5], c[9], *c[7], c[10], *c[11], c[12], *c[13])


@njit
def _row_force(row) -> tuple[float, float, float]:
    """The force on the robot at a contact row (:func:`_contact_row`): f = f_n n + f_1 d_1 + f_2 d_2."""
    return (row[4] * row[5] + row[8] * row[9] + row[12] * row[13],
            row[4] * row[6] + row[8] * row[10] + row[12] * row[14],
            row[4] * row[7] + row[8] * row[11] + row[12] * row[15])


@njit
def _add_contact_wrench(rows, flange, limit, wrench) -> None:
    """wrench += (f, (p - flange) x f) summed over the contact rows, then saturated at +-limit."""
    for r in range(rows.shape[0]):
        row = rows[r]
        fx, fy, fz = _row_force(row)
        rx, ry, rz = row[1] - flange[0], row[2] - flange[1], row[3] - flange[2]
        wrench[0] += fx
        wrench[1] += fy
        wrench[2] += fz
        wrench[3] += ry * fz - rz * fy
        wrench[4] += rz * fx - rx * fz
        wrench[5] += rx * fy - ry * fx
    for i in range(6):
        wrench[i] = min(max(wrench[i], -limit[i]), limit[i])


@njit
def _add_contact_torques(joint_jacobians, rows, torque) -> None:
    """torque += J_p^T f for each contact row (:func:`_contact_row`) of a point p moved by the
    first k joints: (v_i + w_i x p) . f = v_i . f + w_i . (p x f) per joint i (world joint
    Jacobians)."""
    for r in range(rows.shape[0]):
        row = rows[r]
        px, py, pz = row[1], row[2], row[3]
        fx, fy, fz = _row_force(row)
        mx, my, mz = py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx
        for i in range(int(row[0])):
            j = joint_jacobians[:, i]
            torque[i] += j[0] * fx + j[1] * fy + j[2] * fz + j[3] * mx + j[4] * my + j[5] * mz


@njit
def _integrate_reference(q_ref, qd_ref, qdd_ref, dt, qd_max, q_lower, q_upper) -> None:
    """One explicit Euler step of the references, in place: the speed clipped to +-qd_max,
    the position to [q_lower, q_upper], where the speed reference then becomes 0."""
    for i in range(q_ref.shape[0]):
        speed = min(max(qd_ref[i] + qdd_ref[i] * dt, -qd_max[i]), qd_max[i])
        position = q_ref[i] + speed * dt
        if position < q_lower[i] or position > q_upper[i]:
            position, speed = min(max(position, q_lower[i]), q_upper[i]), 0.0
        q_ref[i], qd_ref[i] = position, speed
