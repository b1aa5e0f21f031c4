"""Forward kinematics of the scripted human: a pose vector -> joint positions.

Body proportions are Drillis and Contini's fractions of the height H (REFERENCE.md), capsule
radii those of a 50th-percentile male (H = 1.75 m) scaled by H / 1.75. Heights of the joints
above the floor in the upright pose: hips 0.530 H, shoulders 0.818 H, chin 0.870 H
(= H - head 0.130 H), head centre 0.935 H, ankles 0.039 H. The torso (hip centre to shoulder
centre, 0.288 H) is split at mid-height into an abdomen and a chest segment.

Pose vector (``POSE_NAMES``, 14 floats, SI units, radians):
  x, y: the point of the floor below the hip centre; heading: facing direction, about +z
  from world +x; torso_pitch: forward lean of the trunk about the hip centre.
  Per arm (left, then right): shoulder_azimuth: the arm's plane, 0 straight ahead, > 0
  outwards (mirrored between the arms); shoulder_elevation: angle of the upper arm from
  hanging down, in that plane, pi/2 horizontal, > 0 forwards; elbow: flexion, 0 straight,
  > 0 raises the forearm in the same plane. The arm plane is vertical in the trunk frame.
  Per leg (left, then right): hip: thigh flexion from vertical, > 0 forwards; knee: flexion,
  > 0 swings the shank backwards.

One compiled kernel (``Skeleton.motion``) evaluates the pose: all keypoints, the six points,
and their velocities for a pose rate, with complex-step differentiation inside the kernel
(the kinematics uses only sums, products, sin and cos, so it is analytic in the pose). Poses
are normalised at the boundary to C-contiguous float64 arrays, so the kernel has one signature;
it checks finiteness itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dfgym._jit import njit

POSE_NAMES = (
    "x", "y", "heading", "torso_pitch",
    "left_shoulder_azimuth", "left_shoulder_elevation", "left_elbow",
    "right_shoulder_azimuth", "right_shoulder_elevation", "right_elbow",
    "left_hip", "left_knee", "right_hip", "right_knee",
)
POSE_SIZE = len(POSE_NAMES)
POSE_INDEX = {name: i for i, name in enumerate(POSE_NAMES)}

# Joint positions returned by Skeleton.keypoints, in this order.
KEYPOINT_NAMES = (
    "hip_centre", "mid_torso", "shoulder_centre", "chin", "head_centre",
    "left_shoulder", "left_elbow", "left_wrist", "left_hand",
    "right_shoulder", "right_elbow", "right_wrist", "right_hand",
    "left_hip", "left_knee", "left_ankle",
    "right_hip", "right_knee", "right_ankle",
)
KEYPOINT_INDEX = {name: i for i, name in enumerate(KEYPOINT_NAMES)}

# Points of interest of section 6, in this order: the midpoint of each upper arm and
# forearm (shoulder-elbow, elbow-wrist), the chest centre (midpoint of mid_torso and
# shoulder_centre, 0.75 of the way from the hip centre to the shoulders) and the head centre.
POINT_NAMES = (
    "left_upper_arm", "left_forearm", "right_upper_arm", "right_forearm", "torso", "head",
)
# keypoint index pairs whose midpoints are the POINT_NAMES
POINT_KEYPOINTS = ((5, 6), (6, 7), (9, 10), (10, 11), (1, 2), (4, 4))

REFERENCE_HEIGHT = 1.75  # m, 50th-percentile male

# Drillis and Contini, fractions of H (REFERENCE.md).
FRACTIONS = {
    "upper_arm": 0.186, "forearm": 0.146, "hand": 0.108, "thigh": 0.245, "shank": 0.246,
    "torso": 0.288, "head": 0.130, "shoulder_width": 0.259, "hip_width": 0.191,
    "shoulder_height": 0.818, "hip_height": 0.530,
}

# Capsule radii (m) at REFERENCE_HEIGHT (REFERENCE.md); the abdomen takes the chest's.
RADII = {
    "head": 0.10, "neck": 0.06, "chest": 0.127, "abdomen": 0.127, "upper_arm": 0.043,
    "forearm": 0.033, "hand": 0.043, "thigh": 0.08, "shin": 0.05,
}

N_KEYPOINTS = len(KEYPOINT_NAMES)
_POINT_PAIRS = np.array(POINT_KEYPOINTS)
_COMPLEX_STEP = 1e-30
_F64 = np.dtype(np.float64)
_ZERO_RATE = np.zeros(POSE_SIZE)


@dataclass(frozen=True)
class Dimensions:
    """Segment lengths and radii (m) of a human of height ``height`` (m)."""

    height: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.height) and 1.0 <= self.height <= 2.5):
            raise ValueError(f"height must be in [1.0, 2.5] m, got {self.height!r}")

    def length(self, segment: str) -> float:
        """Length of a segment of FRACTIONS, or of the neck (shoulders to chin)."""
        if segment == "neck":
            return (1.0 - FRACTIONS["head"] - FRACTIONS["shoulder_height"]) * self.height
        return FRACTIONS[segment] * self.height

    def radius(self, body: str) -> float:
        """Radius of a body of RADII, scaled with the height."""
        return RADII[body] * self.height / REFERENCE_HEIGHT


def standing_pose(x: float = 0.0, y: float = 0.0, heading: float = 0.0) -> np.ndarray:
    """Upright, arms hanging, legs straight, at (x, y) facing ``heading``."""
    pose = np.zeros(POSE_SIZE)
    pose[:3] = x, y, heading
    return pose


class Skeleton:
    """Forward kinematics for one body size standing on a floor at height ``floor_z``."""

    def __init__(self, height: float = REFERENCE_HEIGHT, floor_z: float = 0.0) -> None:
        if not math.isfinite(floor_z):
            raise ValueError(f"floor_z must be finite, got {floor_z!r}")
        self.dims = d = Dimensions(float(height))
        self.floor_z = float(floor_z)
        # the kernel's parameters, in the order _motion reads them
        self._lengths = np.array([
            self.floor_z + FRACTIONS["hip_height"] * d.height, d.length("torso"),
            d.length("neck"), 0.5 * d.length("head"), d.length("upper_arm"),
            d.length("forearm"), 0.5 * d.length("hand"), d.length("thigh"), d.length("shank"),
            0.5 * d.length("shoulder_width"), 0.5 * d.length("hip_width")])

    def motion(self, pose: Sequence[float], pose_dot: Sequence[float] | None = None
               ) -> np.ndarray:
        """(2, 25, 3): positions [0] and velocities [1] of the 19 KEYPOINT_NAMES, then of the 6
        POINT_NAMES, at ``pose`` moving at the pose rate ``pose_dot`` (default: at rest).

        Complex-step differentiation in the kernel: f(pose + i h pose_dot) = f + i h J pose_dot
        + O(h^2) with h = 1e-30, so the imaginary part over h is J pose_dot to rounding error
        (no subtraction, no truncation error) and the real part is f.
        """
        q = _as_pose(pose, "pose")
        qd = _ZERO_RATE if pose_dot is None else _as_pose(pose_dot, "pose_dot")
        out = np.empty((2, N_KEYPOINTS + len(POINT_NAMES), 3))
        bad = _motion(q, qd, self._lengths, out)
        if bad:
            raise _pose_error(*((pose, "pose") if bad == 1 else (pose_dot, "pose_dot")))
        return out

    def keypoints(self, pose: Sequence[float]) -> np.ndarray:
        """(19, 3) world positions of KEYPOINT_NAMES at ``pose``."""
        return self.motion(pose)[0, :N_KEYPOINTS]

    def points(self, pose: Sequence[float]) -> np.ndarray:
        """(6, 3) positions of the POINT_NAMES at ``pose``."""
        return self.motion(pose)[0, N_KEYPOINTS:]

    def points_and_velocities(self, pose: Sequence[float], pose_dot: Sequence[float]
                              ) -> tuple[np.ndarray, np.ndarray]:
        """(6, 3) positions of the POINT_NAMES and (6, 3) velocities for the pose rate pose_dot."""
        m = self.motion(pose, pose_dot)
        return m[0, N_KEYPOINTS:], m[1, N_KEYPOINTS:]


def _pose_error(pose: object, name: str) -> ValueError:
    return ValueError(f"{name} must be {POSE_SIZE} finite floats {POSE_NAMES}, got {pose!r}")


def _as_pose(pose: Sequence[float], name: str) -> np.ndarray:
    """``pose`` as a writable C-contiguous float64 (POSE_SIZE,) array (itself when it is one).

    Raises the ValueError naming it for a wrong size or type; the kernel checks finiteness.
    """
    if (type(pose) is np.ndarray and pose.dtype is _F64 and pose.shape == (POSE_SIZE,)
            and pose.flags.c_contiguous and pose.flags.writeable):
        return pose
    try:
        a = pose if isinstance(pose, np.ndarray) else np.asarray(pose, dtype=np.float64)
        ok = a.shape == (POSE_SIZE,) and a.dtype.kind in "fiu"
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise _pose_error(pose, name)
    return np.array(a, dtype=np.float64)


@njit
def _cos_sin(z: complex) -> tuple[complex, complex]:
    """cos z and sin z for z = a + i b with |b| tiny: cosh b = 1 and sinh b = b in float64."""
    c, s = math.cos(z.real), math.sin(z.real)
    return complex(c, -s * z.imag), complex(s, c * z.imag)


@njit
def _motion(q, qd, lengths, out):
    """Fill ``out`` as Skeleton.motion describes; 0, or 1 / 2 if q / qd is not finite."""
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return 1
    for i in range(qd.shape[0]):
        if not math.isfinite(qd[i]):
            return 2
    step = _COMPLEX_STEP
    z = np.empty(q.shape[0], np.complex128)
    for i in range(q.shape[0]):
        z[i] = complex(q[i], step * qd[i])
    kp = np.empty((out.shape[1], 3), np.complex128)
    z0, torso, neck, half_head = lengths[0], lengths[1], lengths[2], lengths[3]
    upper_arm, forearm, half_hand = lengths[4], lengths[5], lengths[6]
    thigh, shank, half_shoulders, half_hips = lengths[7], lengths[8], lengths[9], lengths[10]
    # trunk and head (keypoints 0-4)
    x, y = z[0], z[1]
    ch, sh = _cos_sin(z[2])
    cp, sp = _cos_sin(z[3])
    ux, uy, uz = sp * ch, sp * sh, cp  # trunk axis
    fx, fy, fz = cp * ch, cp * sh, -sp  # trunk forward
    lx, ly = -sh, ch  # left, horizontal
    along = (0.0, 0.5 * torso, torso, torso + neck, torso + neck + half_head)
    for k in range(5):
        a = along[k]
        kp[k, 0], kp[k, 1], kp[k, 2] = x + a * ux, y + a * uy, z0 + a * uz
    sx, sy, sz = kp[2, 0], kp[2, 1], kp[2, 2]
    # arms (keypoints 5-8 left, 9-12 right): shoulder, elbow, wrist, hand centre
    for arm in range(2):
        side, i, k = 1.0 - 2.0 * arm, 4 + 3 * arm, 5 + 4 * arm
        ca, sa = _cos_sin(z[i])
        sa = side * sa
        px, py, pz = ca * fx + sa * lx, ca * fy + sa * ly, ca * fz  # arm plane direction
        ce, se = _cos_sin(z[i + 1])
        cf, sf = _cos_sin(z[i + 1] + z[i + 2])
        w = side * half_shoulders
        kp[k, 0], kp[k, 1], kp[k, 2] = sx + w * lx, sy + w * ly, sz
        kp[k + 1, 0] = kp[k, 0] + upper_arm * (se * px - ce * ux)
        kp[k + 1, 1] = kp[k, 1] + upper_arm * (se * py - ce * uy)
        kp[k + 1, 2] = kp[k, 2] + upper_arm * (se * pz - ce * uz)
        dx, dy, dz = sf * px - cf * ux, sf * py - cf * uy, sf * pz - cf * uz  # forearm
        kp[k + 2, 0] = kp[k + 1, 0] + forearm * dx
        kp[k + 2, 1] = kp[k + 1, 1] + forearm * dy
        kp[k + 2, 2] = kp[k + 1, 2] + forearm * dz
        kp[k + 3, 0] = kp[k + 2, 0] + half_hand * dx
        kp[k + 3, 1] = kp[k + 2, 1] + half_hand * dy
        kp[k + 3, 2] = kp[k + 2, 2] + half_hand * dz
    # legs (keypoints 13-15 left, 16-18 right): hip, knee, ankle
    for leg in range(2):
        side, i, k = 1.0 - 2.0 * leg, 10 + 2 * leg, 13 + 3 * leg
        w = side * half_hips
        ct, st = _cos_sin(z[i])
        cs, ss = _cos_sin(z[i] - z[i + 1])
        st, ss = thigh * st, shank * ss
        kp[k, 0], kp[k, 1], kp[k, 2] = x - w * sh, y + w * ch, z0
        kp[k + 1, 0], kp[k + 1, 1] = kp[k, 0] + st * ch, kp[k, 1] + st * sh
        kp[k + 1, 2] = z0 - thigh * ct
        kp[k + 2, 0], kp[k + 2, 1] = kp[k + 1, 0] + ss * ch, kp[k + 1, 1] + ss * sh
        kp[k + 2, 2] = kp[k + 1, 2] - shank * cs
    # points of interest: midpoints of keypoint pairs
    for n in range(_POINT_PAIRS.shape[0]):
        i, j = _POINT_PAIRS[n, 0], _POINT_PAIRS[n, 1]
        for c in range(3):
            kp[N_KEYPOINTS + n, c] = (kp[i, c] + kp[j, c]) * 0.5
    for k in range(out.shape[1]):
        for c in range(3):
            out[0, k, c] = kp[k, c].real
            out[1, k, c] = kp[k, c].imag / step
    return 0
