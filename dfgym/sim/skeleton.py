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

The kinematics is plain Python arithmetic (a few microseconds; NumPy's per-call overhead on
3-vectors costs ten times more) and uses only sums, products, sin and cos, so that it is
analytic in the pose: velocities come from complex-step differentiation.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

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

_COMPLEX_STEP = 1e-30

Trig = Callable[[complex], complex]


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


def check_pose(pose: Sequence[float], name: str = "pose") -> list[float]:
    """Return ``pose`` as a list of POSE_SIZE finite floats, or raise ValueError naming it."""
    try:
        a = pose if isinstance(pose, np.ndarray) else np.asarray(pose, dtype=np.float64)
        ok = a.shape == (POSE_SIZE,) and a.dtype.kind in "fiu"
    except (TypeError, ValueError):
        ok = False
    values = a.tolist() if ok else []
    if not (ok and math.isfinite(sum(values))):
        raise ValueError(f"{name} must be {POSE_SIZE} finite floats {POSE_NAMES}, got {pose!r}")
    return values


class Skeleton:
    """Forward kinematics for one body size standing on a floor at height ``floor_z``."""

    def __init__(self, height: float = REFERENCE_HEIGHT, floor_z: float = 0.0) -> None:
        if not math.isfinite(floor_z):
            raise ValueError(f"floor_z must be finite, got {floor_z!r}")
        self.dims = d = Dimensions(float(height))
        self.floor_z = float(floor_z)
        self._hip_z = self.floor_z + FRACTIONS["hip_height"] * d.height
        self._torso = d.length("torso")
        self._neck = d.length("neck")
        self._half_head = 0.5 * d.length("head")
        self._upper_arm = d.length("upper_arm")
        self._forearm = d.length("forearm")
        self._half_hand = 0.5 * d.length("hand")
        self._thigh = d.length("thigh")
        self._shank = d.length("shank")
        self._half_shoulders = 0.5 * d.length("shoulder_width")
        self._half_hips = 0.5 * d.length("hip_width")

    def keypoints(self, pose: Sequence[float]) -> np.ndarray:
        """(19, 3) world positions of KEYPOINT_NAMES at ``pose``."""
        return np.array(self.keypoint_tuples(check_pose(pose)))

    def keypoint_tuples(self, q: list[float]) -> list[tuple[float, float, float]]:
        """The keypoints as 3-tuples, for a pose already checked by :func:`check_pose`."""
        return self._upper_body(q, math.sin, math.cos) + self._legs(q, math.sin, math.cos)

    def points(self, pose: Sequence[float]) -> np.ndarray:
        """(6, 3) positions of the POINT_NAMES at ``pose``."""
        kp = self._upper_body(check_pose(pose), math.sin, math.cos)
        return np.array(_midpoints(kp))

    def points_and_velocities(self, pose: Sequence[float], pose_dot: Sequence[float]
                              ) -> tuple[np.ndarray, np.ndarray]:
        """(6, 3) positions of the POINT_NAMES and (6, 3) velocities for the pose rate pose_dot.

        Complex-step differentiation: f(pose + i h pose_dot) = f + i h J pose_dot + O(h^2)
        with h = 1e-30, so the imaginary part over h is J pose_dot to rounding error (no
        subtraction, no truncation error) and the real part is f exactly.
        """
        q, qd = check_pose(pose), check_pose(pose_dot, "pose_dot")
        z = [a + 1j * _COMPLEX_STEP * b for a, b in zip(q, qd)]
        pz = np.array(_midpoints(self._upper_body(z, cmath.sin, cmath.cos)))
        return pz.real, pz.imag / _COMPLEX_STEP

    def _upper_body(self, q: list, sin: Trig, cos: Trig) -> list[tuple]:
        """Keypoints 0-12 (trunk, head, arms) as 3-tuples."""
        x, y, h, p = q[0], q[1], q[2], q[3]
        ch, sh, cp, sp = cos(h), sin(h), cos(p), sin(p)
        ux, uy, uz = sp * ch, sp * sh, cp  # trunk axis
        fx, fy, fz = cp * ch, cp * sh, -sp  # trunk forward
        lx, ly = -sh, ch  # left, horizontal
        z0 = self._hip_z
        k = [0.0, 0.5 * self._torso, self._torso, self._torso + self._neck,
             self._torso + self._neck + self._half_head]
        out = [(x + a * ux, y + a * uy, z0 + a * uz) for a in k]
        sx, sy, sz = out[2]
        for side, i in ((1.0, 4), (-1.0, 7)):
            az, el, eb = q[i], q[i + 1], q[i + 2]
            ca, sa = cos(az), side * sin(az)
            px, py, pz = ca * fx + sa * lx, ca * fy + sa * ly, ca * fz  # arm plane direction
            ce, se, cf, sf = cos(el), sin(el), cos(el + eb), sin(el + eb)
            w = side * self._half_shoulders
            a, b, c = self._upper_arm, self._forearm, self._half_hand
            s0 = (sx + w * lx, sy + w * ly, sz)
            e0 = (s0[0] + a * (se * px - ce * ux), s0[1] + a * (se * py - ce * uy),
                  s0[2] + a * (se * pz - ce * uz))
            dx, dy, dz = sf * px - cf * ux, sf * py - cf * uy, sf * pz - cf * uz  # forearm
            w0 = (e0[0] + b * dx, e0[1] + b * dy, e0[2] + b * dz)
            out += [s0, e0, w0, (w0[0] + c * dx, w0[1] + c * dy, w0[2] + c * dz)]
        return out

    def _legs(self, q: list, sin: Trig, cos: Trig) -> list[tuple]:
        """Keypoints 13-18 (hips, knees, ankles) as 3-tuples."""
        x, y, h = q[0], q[1], q[2]
        ch, sh = cos(h), sin(h)
        z0, a, b = self._hip_z, self._thigh, self._shank
        out = []
        for side, i in ((1.0, 10), (-1.0, 12)):
            th, kn = q[i], q[i + 1]
            w = side * self._half_hips
            h0 = (x - w * sh, y + w * ch, z0)
            st, ss = a * sin(th), b * sin(th - kn)
            k0 = (h0[0] + st * ch, h0[1] + st * sh, z0 - a * cos(th))
            out += [h0, k0, (k0[0] + ss * ch, k0[1] + ss * sh, k0[2] - b * cos(th - kn))]
        return out


def _midpoints(kp: list[tuple]) -> list[tuple]:
    return [((kp[i][0] + kp[j][0]) * 0.5, (kp[i][1] + kp[j][1]) * 0.5, (kp[i][2] + kp[j][2]) * 0.5)
            for i, j in POINT_KEYPOINTS]
