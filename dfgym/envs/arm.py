"""A robot of :mod:`dfgym.models` simulated in PyBullet, driven by torques or by joint references."""

from __future__ import annotations

import numpy as np
import pybullet as p

from dfgym.models import RobotModel


class SimArm:
    """The URDF of ``model`` in a PyBullet client, its joints matched to the model's by name.

    ``control_mode="torque"``: the default velocity motors are switched off and
    :meth:`apply_torque` drives the joints (no joint or link damping, so the motion is eq 8).
    ``control_mode="position"``: PyBullet's joint position/velocity loops track the references
    given to :meth:`apply_reference` (the inner loops of Fig. 4).
    """

    def __init__(self, client_id: int, model: RobotModel, control_mode: str,
                 position_gain: float = 0.5, velocity_gain: float = 1.0) -> None:
        if control_mode not in ("torque", "position"):
            raise ValueError(f"control_mode must be 'torque' or 'position', got {control_mode!r}")
        self.model = model
        self.control_mode = control_mode
        self._cid = client_id
        self.body = p.loadURDF(
            str(model.urdf_path), useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client_id,
        )
        by_name = {
            p.getJointInfo(self.body, j, physicsClientId=client_id)[1].decode(): j
            for j in range(p.getNumJoints(self.body, physicsClientId=client_id))
        }
        self.joints = [by_name[name] for name in model.joint_names]
        self.links = list(range(-1, p.getNumJoints(self.body, physicsClientId=client_id)))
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
        if control_mode == "torque":
            p.setJointMotorControlArray(self.body, self.joints, p.VELOCITY_CONTROL,
                                        forces=[0.0] * n, physicsClientId=client_id)

    COLOR = (0.95, 0.55, 0.1, 1.0)
    VELOCITY_CAP_FACTOR = 2.0
    """PyBullet clamps every joint speed at this multiple of the model's largest velocity limit."""

    def reset(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Teleport the joints to (q, qd)."""
        for j, qj, qdj in zip(self.joints, q, qd):
            p.resetJointState(self.body, j, qj, qdj, physicsClientId=self._cid)
        if self.control_mode == "position":
            self.apply_reference(q, qd)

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
