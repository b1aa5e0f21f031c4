"""Robot models built on Pinocchio from the URDFs in ``assets/``.

Forward kinematics, the wire model used by the danger field (eq 1-3), Jacobians, and the
dynamic model of eq 8: B(q) qdd + h(q, qd) qd + g(q) = T + T_ext.

Each :class:`RobotModel` parses its own URDF (about half a millisecond) and owns its own
``pin.Model`` and ``pin.Data``: two models never share mutable state, so every environment
can hold its own. One RobotModel is not meant to be called from several threads at once.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from dfgym._assets import asset_path
from dfgym._jit import njit
from dfgym.robots import robot_spec

_FLOAT64 = np.dtype(np.float64)
# Segments shorter than this (m) are dropped from the wire model.
_MIN_SEGMENT_LENGTH = 1e-9

class KinematicsResult(NamedTuple):
    """Everything the danger field and the controllers need at one configuration.

    a, b: (L, 3) segment start and end points in the world frame; b[i] is a[i + 1].
    ja, jb: (L, 3, n) positional Jacobians of a and b (world axes).
    ee_position: (3,), ee_rotation: (3, 3) of the end-effector frame in the world.
    ee_jacobian: (6, n) geometric Jacobian of the end-effector frame, linear rows first,
        then angular, LOCAL_WORLD_ALIGNED (origin of the frame, world axes).
    joint_jacobians: (6, n) Pinocchio's WORLD joint Jacobians: column i is joint i's unit twist
        (v_i; w_i) at the world origin, so a point p moved by joints 1..k moves at
        sum_{i <= k} (v_i + w_i x p) qd_i (:meth:`RobotModel.moving_joints` gives k).
    a, b, ja, jb and ee_position are views of two arrays owned by this result (b[i] is a[i + 1]),
    C-contiguous and writeable: the layout the compiled danger field takes without a copy.
    :meth:`RobotModel.kinematics` returns the same result again for the same q, and ``segments``,
    ``segment_jacobians``, ``ee_pose`` and ``ee_jacobian`` return its arrays: do not modify them.
    """

    a: np.ndarray
    b: np.ndarray
    ja: np.ndarray
    jb: np.ndarray
    ee_position: np.ndarray
    ee_rotation: np.ndarray
    ee_jacobian: np.ndarray
    joint_jacobians: np.ndarray

def load_robot(name: str) -> RobotModel:
    """Return a new :class:`RobotModel` of the robot ``name`` of :data:`dfgym.robots.ROBOTS`."""
    spec = robot_spec(name)
    path = Path(spec.urdf)
    return RobotModel(name, path if path.is_absolute() else asset_path(spec.urdf), spec.ee_frame)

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
        urdf = ElementTree.parse(self.urdf_path).getroot()
        capsules = _collision_capsules(urdf, self.urdf_path)
        for link in urdf.iter("link"):  # Pinocchio's URDF parser knows no capsules; it needs none
            for collision in link.findall("collision"):
                link.remove(collision)
        self.model = pin.buildModelFromXML(ElementTree.tostring(urdf, encoding="unicode"))
        self._data = self.model.createData()
        self._key: bytes | None = None  # the bytes of the latest q, and what was computed at it
        self._memo: dict[str, object] = {}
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
        self._shape = (n,)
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
        self._point_views = [oMi[j].translation for j in kept] + [ee.translation]
        # joint columns that move each point: a joint origin is moved by the joints before it,
        # the end-effector frame by all of them (a serial chain)
        self._point_columns = np.array([j - 1 for j in kept] + [n], dtype=np.int64)
        self._joint_jacobians = data.J  # live view, (6, n), world frame, filled by computeJointJacobians
        self._ee_rotation_view = ee.rotation
        names = [model.names[j] for j in kept] + [ee_frame]
        self.segment_frames = tuple(zip(names[:-1], names[1:]))
        self.n_segments = len(kept)
        wire = np.array(self._point_views)
        self.link_radii = _readonly(self._match_capsules(capsules, wire))
        #: bound (m) of every wire-model point's distance from the base: the first point's
        #: distance plus the segment lengths (constant along a serial chain)
        self.reach = float(np.linalg.norm(wire[0]) + np.linalg.norm(np.diff(wire, axis=0), axis=1).sum())

    def _match_capsules(self, capsules, points: np.ndarray) -> np.ndarray:
        """Radius of each wire-model segment, from the collision capsule that lies on it (at
        q = 0, ``points`` the wire model's points); ValueError if a segment has none."""
        model, data = self.model, self._data
        radii = np.full(self.n_segments, np.nan)
        for link, (ends, radius) in capsules.items():
            if not model.existFrame(link):
                raise ValueError(f"{self.urdf_path}: collision capsule on unknown link {link!r}")
            frame = model.frames[model.getFrameId(link)]
            placement = data.oMi[frame.parentJoint] * frame.placement
            world = np.array([placement.act(end) for end in ends])
            for i in range(self.n_segments):
                segment = points[i : i + 2]
                if min(np.abs(world - segment).max(), np.abs(world[::-1] - segment).max()) < 1e-9:
                    radii[i] = radius
                    break
            else:
                raise ValueError(f"{self.urdf_path}: the capsule of link {link!r} lies on no wire-model segment")
        if np.isnan(radii).any():
            missing = [self.segment_frames[i] for i in np.flatnonzero(np.isnan(radii))]
            raise ValueError(f"{self.urdf_path}: no collision capsule on the wire-model segments {missing}")
        return radii

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, nq={self.nq}, segments={self.n_segments})"

    def __reduce__(self):
        # Rebuild from the URDF when pickled (pin.Data is per process).
        return (RobotModel, (self.name, self.urdf_path, self.ee_frame))

    def _check(self, x: np.ndarray, arg: str) -> np.ndarray:
        if type(x) is not np.ndarray or x.dtype is not _FLOAT64:
            x = np.asarray(x, dtype=np.float64)
        if x.shape != self._shape:
            raise ValueError(f"{arg} must have shape ({self.nq},), got shape {x.shape}")
        if not math.isfinite(sum(x.tolist())) and not np.isfinite(x).all():  # the sum is faster
            raise ValueError(f"{arg} must be finite, got {x}")
        return x

    def _at(self, q: np.ndarray) -> tuple[np.ndarray, dict[str, object]]:
        """q checked, and what was computed at it: within one env step the env, the policy and
        the evaluation's recorder read the same configuration, so the kinematics, B(q) and g(q)
        of the latest q (bit for bit) are kept, not recomputed."""
        if type(q) is np.ndarray and q.dtype is _FLOAT64 and q.shape == self._shape and q.tobytes() == self._key:
            return q, self._memo  # checked when it was first seen
        q = self._check(q, "q")
        self._key, self._memo = q.tobytes(), {}
        return q, self._memo

    def kinematics(self, q: np.ndarray) -> KinematicsResult:
        """Wire model, its Jacobians and the end-effector pose and Jacobian, in one pass.

        The same q as the previous call (bit for bit) returns the previous result.
        """
        q, memo = self._at(q)
        result = memo.get("kinematics")
        if result is not None:
            return result
        pin.computeJointJacobians(self.model, self._data, q)  # also runs forward kinematics
        pin.updateFramePlacement(self.model, self._data, self._ee_id)
        points = np.array(self._point_views)
        jp = np.empty((len(points), 3, self.nq))
        ee_jacobian = np.empty((6, self.nq))
        joint_jacobians = np.array(self._joint_jacobians, order="C")
        _point_jacobians(joint_jacobians, points, self._point_columns, jp, ee_jacobian)
        # a, b, ja, jb, ee_position, ee_rotation, ee_jacobian, joint_jacobians
        result = memo["kinematics"] = KinematicsResult(points[:-1], points[1:], jp[:-1], jp[1:], points[-1],
                                                       self._ee_rotation_view.copy(), ee_jacobian, joint_jacobians)
        return result

    def moving_joints(self, link: str) -> int:
        """How many joints move URDF link ``link``: the first k of the serial chain."""
        if not self.model.existFrame(link, pin.FrameType.BODY):
            raise ValueError(f"{self.urdf_path}: no link named {link!r}")
        return int(self.model.frames[self.model.getFrameId(link, pin.FrameType.BODY)].parentJoint)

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
        """Inertia matrix B(q) of eq 8, (n, n), symmetric positive definite; read-only (the same
        array again for the same q)."""
        q, memo = self._at(q)
        b = memo.get("mass_matrix")
        if b is None:
            b = np.empty((self.nq, self.nq))
            _symmetric_from_upper(pin.crba(self.model, self._data, q), b)  # crba fills the upper triangle
            b.flags.writeable = False
            memo["mass_matrix"] = b
        return b

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Kinetic energy 1/2 qd^T B(q) qd of eq 8 (J), from Pinocchio's link velocities."""
        return pin.computeKineticEnergy(self.model, self._data, self._check(q, "q"), self._check(qd, "qd"))

    def coriolis(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Matrix h(q, qd) of eq 8 (n, n), with dB/dt - 2 h skew-symmetric (Prop. 3.2)."""
        q = self._check(q, "q")
        qd = self._check(qd, "qd")
        return pin.computeCoriolisMatrix(self.model, self._data, q, qd).copy()

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint torques (n,) of eq 8, B(q) qdd + h(q, qd) qd + g(q), for the accelerations ``qdd``
        (Pinocchio's recursive Newton-Euler)."""
        return pin.rnea(self.model, self._data, self._check(q, "q"), self._check(qd, "qd"),
                        self._check(qdd, "qdd")).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q) of eq 8, (n,); read-only (the same array again for the same q)."""
        q, memo = self._at(q)
        g = memo.get("gravity")
        if g is None:
            g = pin.computeGeneralizedGravity(self.model, self._data, q).copy()
            g.flags.writeable = False
            memo["gravity"] = g
        return g

@njit
def _symmetric_from_upper(upper, out) -> None:
    """``out`` = the symmetric matrix whose upper triangle is ``upper``'s."""
    for i in range(upper.shape[0]):
        for j in range(i, upper.shape[0]):
            out[i, j] = out[j, i] = upper[i, j]


@njit
def _point_jacobians(joint_jacobians, points, columns, jp, ee_jacobian) -> None:
    """Positional Jacobians (k, 3, n) of world points from Pinocchio's world-frame joint
    Jacobians (6, n): column i of point k is v_i + w_i x p_k for its first ``columns[k]``
    joints, 0 after them; ``ee_jacobian`` (6, n) gets the last point's rows and the angular ones."""
    jp[:] = 0.0
    for k in range(points.shape[0]):
        px, py, pz = points[k, 0], points[k, 1], points[k, 2]
        for i in range(columns[k]):
            wx, wy, wz = joint_jacobians[3, i], joint_jacobians[4, i], joint_jacobians[5, i]
            jp[k, 0, i] = joint_jacobians[0, i] + wy * pz - wz * py
            jp[k, 1, i] = joint_jacobians[1, i] + wz * px - wx * pz
            jp[k, 2, i] = joint_jacobians[2, i] + wx * py - wy * px
    ee_jacobian[:3] = jp[points.shape[0] - 1]
    ee_jacobian[3:] = joint_jacobians[3:]


def _collision_capsules(urdf: ElementTree.Element, path: Path) -> dict[str, tuple[np.ndarray, float]]:
    """Link name -> (the two cap centres (2, 3) in the link frame, radius) of every collision
    capsule in a URDF (a capsule lies along its origin's z axis; ``length`` excludes the caps).
    ValueError for a collision shape other than a capsule or a link with two."""
    capsules = {}
    for link in urdf.iter("link"):
        name = link.get("name")
        for collision in link.findall("collision"):
            shape = collision.find("geometry/capsule")
            if shape is None or name in capsules:
                raise ValueError(f"{path}: link {name!r}: the danger-field robots need one capsule "
                                 "per link as collision shape")
            origin = collision.find("origin")
            xyz = np.array(origin.get("xyz", "0 0 0").split(), dtype=np.float64) if origin is not None else np.zeros(3)
            rpy = np.array(origin.get("rpy", "0 0 0").split(), dtype=np.float64) if origin is not None else np.zeros(3)
            axis = pin.rpy.rpyToMatrix(*rpy)[:, 2] * (0.5 * float(shape.get("length")))
            capsules[name] = (np.array([xyz - axis, xyz + axis]), float(shape.get("radius")))
    return capsules
