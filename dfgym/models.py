"""Robot models built on Pinocchio from the URDFs in ``assets/``.

Forward kinematics, the wire model used by the danger field (eq 1-3), Jacobians, and the
dynamic model of eq 8: B(q) qdd + h(q, qd) qd + g(q) = T + T_ext.

Each :class:`RobotModel` parses its own URDF (about half a millisecond) and owns its own
``pin.Model`` and ``pin.Data``: two models never share mutable state, so every environment
can hold its own. One RobotModel is not meant to be called from several threads at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from dfgym._assets import asset_path

ROBOT_NAMES = ("planar2dof", "irb140")

# name -> (URDF file in assets/, end-effector frame)
_ROBOTS = {
    "planar2dof": ("planar_2dof.urdf", "tool"),
    "irb140": ("irb140.urdf", "tool0"),
}

# Segments shorter than this (m) are dropped from the wire model.
_MIN_SEGMENT_LENGTH = 1e-9

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True, slots=True)
class KinematicsResult:
    """Everything the danger field and the controllers need at one configuration.

    a, b: (L, 3) segment start and end points in the world frame; b[i] is a[i + 1].
    ja, jb: (L, 3, n) positional Jacobians of a and b (world axes).
    ee_position: (3,), ee_rotation: (3, 3) of the end-effector frame in the world.
    ee_jacobian: (6, n) geometric Jacobian of the end-effector frame, linear rows first,
        then angular, LOCAL_WORLD_ALIGNED (origin of the frame, world axes).
    a, b, ja, jb and ee_position are read-only views of two arrays owned by this result.
    """

    a: np.ndarray
    b: np.ndarray
    ja: np.ndarray
    jb: np.ndarray
    ee_position: np.ndarray
    ee_rotation: np.ndarray
    ee_jacobian: np.ndarray


def load_robot(name: str) -> RobotModel:
    """Return a new :class:`RobotModel` for ``name``, one of :data:`ROBOT_NAMES`."""
    if name not in _ROBOTS:
        raise ValueError(f"unknown robot {name!r}; known robots: {', '.join(ROBOT_NAMES)}")
    urdf, ee_frame = _ROBOTS[name]
    return RobotModel(name, asset_path(urdf), ee_frame)


def _readonly(x: np.ndarray) -> np.ndarray:
    x = np.array(x, dtype=np.float64)
    x.flags.writeable = False
    return x


class RobotModel:
    """A fixed-base serial arm with revolute joints, loaded from a URDF.

    Wire model (the robot "segments" of eq 1-3): the polyline through the joint origins
    1..n and then the end-effector frame origin; segment i runs from joint origin i to joint
    origin i + 1, the last one from joint origin n to the end-effector frame. A joint origin
    that coincides with the next point is skipped (no zero-length segments), and the
    polyline always ends at the end-effector frame: ``b[-1]`` is the end-effector position.
    Planar arm: L = 2, joint1 -> joint2 -> tool. IRB-140: L = 5, joint_1 -> joint_2 ->
    joint_3 -> joint_4 -> joint_5 -> tool0 (the joint_6 origin coincides with the flange).
    ``segment_frames`` names the two endpoints of each segment.
    """

    def __init__(self, name: str, urdf_path: str | Path, ee_frame: str) -> None:
        self.name = name
        self.urdf_path = Path(urdf_path)
        self.model = pin.buildModelFromUrdf(str(self.urdf_path))
        self._data = self.model.createData()
        model = self.model
        n = model.nq
        if not model.existFrame(ee_frame):
            raise ValueError(f"{self.urdf_path}: no frame named {ee_frame!r}")
        serial = all(model.parents[j] == j - 1 for j in range(1, model.njoints))
        if model.nv != n or not serial or model.frames[model.getFrameId(ee_frame)].parentJoint != n:
            raise ValueError(
                f"{self.urdf_path}: expected a serial chain of 1-DOF joints ending at {ee_frame!r}"
            )
        self.nq = n
        self.joint_names = tuple(model.names[j] for j in range(1, model.njoints))
        self.ee_frame = ee_frame
        self.q_lower = _readonly(model.lowerPositionLimit)
        self.q_upper = _readonly(model.upperPositionLimit)
        self.qd_max = _readonly(model.velocityLimit)
        self.effort_max = _readonly(model.effortLimit)

        self._ee_id = model.getFrameId(ee_frame)
        # Wire-model points: joint origins 1..n, then the end-effector frame. A joint origin
        # that coincides with the next point is skipped (its segment has zero length);
        # distances between consecutive points are constant (both are fixed on one link),
        # so they are read at q = 0.
        data = self._data
        pin.forwardKinematics(model, data, pin.neutral(model))
        pin.updateFramePlacement(model, data, self._ee_id)
        # Live views into Data (eigenpy references), valid after each forward kinematics.
        oMi = data.oMi.tolist()
        ee = data.oMf.tolist()[self._ee_id]
        # point i is joint i + 1's origin for i < n, the end-effector frame for i = n
        points = [*(oMi[j].translation for j in range(1, n + 1)), ee.translation]
        kept = [
            i + 1
            for i in range(n)
            if np.linalg.norm(points[i + 1] - points[i]) > _MIN_SEGMENT_LENGTH
        ]
        self._point_joints = kept
        self._point_views = [oMi[j].translation for j in kept] + [ee.translation]
        self._ee_rotation_view = ee.rotation
        names = [model.names[j] for j in kept] + [ee_frame]
        self.segment_frames = tuple(zip(names[:-1], names[1:]))
        self.n_segments = len(kept)
        upper = np.triu_indices(n, 1)  # flat indices of the strict upper / lower triangles
        self._upper = np.ravel_multi_index(upper, (n, n))
        self._lower = np.ravel_multi_index(upper[::-1], (n, n))

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, nq={self.nq}, segments={self.n_segments})"

    def __reduce__(self):
        # Rebuild from the URDF when pickled (pin.Data is per process).
        return (RobotModel, (self.name, self.urdf_path, self.ee_frame))

    def _check(self, x: np.ndarray, arg: str) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.nq,):
            raise ValueError(f"{arg} must have shape ({self.nq},), got shape {x.shape}")
        if not np.isfinite(x).all():
            raise ValueError(f"{arg} must be finite, got {x}")
        return x

    def kinematics(self, q: np.ndarray) -> KinematicsResult:
        """Wire model, its Jacobians and the end-effector pose and Jacobian, in one pass."""
        q = self._check(q, "q")
        model, data = self.model, self._data
        pin.computeJointJacobians(model, data, q)  # also runs forward kinematics
        pin.updateFramePlacement(model, data, self._ee_id)
        points = np.array(self._point_views)
        ee_jacobian = pin.getFrameJacobian(model, data, self._ee_id, _LWA)
        jp = np.array(
            [pin.getJointJacobian(model, data, j, _LWA) for j in self._point_joints]
            + [ee_jacobian]
        )[:, :3]
        points.flags.writeable = False
        jp.flags.writeable = False
        return KinematicsResult(
            a=points[:-1],
            b=points[1:],
            ja=jp[:-1],
            jb=jp[1:],
            ee_position=points[-1],
            ee_rotation=self._ee_rotation_view.copy(),
            ee_jacobian=ee_jacobian,
        )

    def segments(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wire-model segment endpoints (a, b), each (L, 3), in the world frame."""
        k = self.kinematics(q)
        return k.a, k.b

    def segment_jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positional Jacobians (ja, jb), each (L, 3, n), of the segment endpoints."""
        k = self.kinematics(q)
        return k.ja, k.jb

    def ee_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation matrix (3, 3) of the end-effector frame in the world."""
        k = self.kinematics(q)
        return k.ee_position, k.ee_rotation

    def ee_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian (6, n) of the end-effector frame: [linear; angular], world axes."""
        return self.kinematics(q).ee_jacobian

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix B(q) of eq 8, (n, n), symmetric positive definite."""
        q = self._check(q, "q")
        b = pin.crba(self.model, self._data, q).copy()  # upper triangle only
        flat = b.reshape(-1)
        flat[self._lower] = flat[self._upper]
        return b

    def coriolis(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Matrix h(q, qd) of eq 8 (n, n), with dB/dt - 2 h skew-symmetric (Prop. 3.2)."""
        q = self._check(q, "q")
        qd = self._check(qd, "qd")
        return pin.computeCoriolisMatrix(self.model, self._data, q, qd).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q) of eq 8, (n,)."""
        q = self._check(q, "q")
        return pin.computeGeneralizedGravity(self.model, self._data, q).copy()
