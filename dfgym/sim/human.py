"""A scripted human of capsules, moved kinematically in a :class:`~dfgym.sim.world.World`.

Fourteen static bodies (mass 0: they collide with the robot but physics never moves them),
one per segment of the :mod:`~dfgym.sim.skeleton` (BODY_NAMES). Each capsule's axis runs
between two keypoints of the skeleton; the head and the hands are spheres centred on their
keypoints. Separate bodies rather than one multibody: moving 14 bodies costs about 8 us
(0.55 us each), a 13-link multibody 5 us but it then needs relative joint quaternions, link
masses for Featherstone, and (body, link) pairs to name regions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from dfgym.sim.skeleton import (KEYPOINT_INDEX, POINT_NAMES, REFERENCE_HEIGHT, Skeleton,
                                check_pose, standing_pose)
from dfgym.sim.world import World

__all__ = ["BODY_NAMES", "BODY_REGIONS", "Human", "POINT_NAMES"]

_SKIN = (0.87, 0.72, 0.60, 1.0)
_SHIRT = (0.20, 0.35, 0.65, 1.0)
_TROUSERS = (0.25, 0.25, 0.30, 1.0)

# body name -> (RADII key, first keypoint, second keypoint (same for a sphere), colour)
_BODIES = {
    "head": ("head", "head_centre", "head_centre", _SKIN),
    "neck": ("neck", "shoulder_centre", "chin", _SKIN),
    "chest": ("chest", "mid_torso", "shoulder_centre", _SHIRT),
    "abdomen": ("abdomen", "hip_centre", "mid_torso", _SHIRT),
    "left_upper_arm": ("upper_arm", "left_shoulder", "left_elbow", _SHIRT),
    "left_forearm": ("forearm", "left_elbow", "left_wrist", _SKIN),
    "left_hand": ("hand", "left_hand", "left_hand", _SKIN),
    "right_upper_arm": ("upper_arm", "right_shoulder", "right_elbow", _SHIRT),
    "right_forearm": ("forearm", "right_elbow", "right_wrist", _SKIN),
    "right_hand": ("hand", "right_hand", "right_hand", _SKIN),
    "left_thigh": ("thigh", "left_hip", "left_knee", _TROUSERS),
    "left_shin": ("shin", "left_knee", "left_ankle", _TROUSERS),
    "right_thigh": ("thigh", "right_hip", "right_knee", _TROUSERS),
    "right_shin": ("shin", "right_knee", "right_ankle", _TROUSERS),
}
BODY_NAMES = tuple(_BODIES)

# ISO/TS 15066 Annex A body region of each kind of body (REFERENCE.md's table). The head
# sphere also covers the face, whose limits are lower; transient head contact is not
# permitted in any case.
BODY_REGIONS = {
    "head": "skull/forehead", "neck": "neck", "chest": "chest", "abdomen": "abdomen",
    "upper_arm": "upper arm/elbow", "forearm": "lower arm/wrist", "hand": "hands/fingers",
    "thigh": "thighs/knees", "shin": "lower legs",
}

_IDENTITY = (0.0, 0.0, 0.0, 1.0)


class Human:
    """A human of height ``height`` (m) standing on the floor z = ``floor_z`` of ``world``.

    Created at ``pose`` (default: upright at the origin); move it with :meth:`set_pose`
    before stepping the world. Attributes: ``body_ids`` (in BODY_NAMES order), ``regions``
    (body id -> ISO/TS 15066 region of BODY_REGIONS), ``skeleton`` (its kinematics).
    """

    def __init__(self, world: World, height: float = REFERENCE_HEIGHT, floor_z: float = 0.0,
                 pose: Sequence[float] | None = None) -> None:
        self.skeleton = Skeleton(height, floor_z)
        dims = self.skeleton.dims
        kp = self.skeleton.keypoints(standing_pose())
        ids, regions, segments = [], {}, []
        for kind, a, b, rgba in _BODIES.values():
            ia, ib = KEYPOINT_INDEX[a], KEYPOINT_INDEX[b]
            radius = dims.radius(kind)
            if ia == ib:
                body = world.create_sphere(radius, kp[ia].tolist(), rgba=rgba)
                inverse_length = 0.0
            else:
                length = float(np.linalg.norm(kp[ib] - kp[ia]))
                body = world.create_capsule(radius, length, kp[ia].tolist(), rgba=rgba)
                inverse_length = 1.0 / length
            ids.append(body)
            regions[body] = BODY_REGIONS[kind]
            segments.append((body, ia, ib, inverse_length))
        self.body_ids: tuple[int, ...] = tuple(ids)
        self.regions: dict[int, str] = regions
        self._segments = tuple(segments)
        self.capsule_radii = np.array([dims.radius(kind) for kind, *_ in _BODIES.values()])
        self.capsule_ends = np.zeros((len(ids), 2, 3))
        self._reset = world.client.resetBasePositionAndOrientation
        self.set_pose(standing_pose() if pose is None else pose)

    def set_pose(self, pose: Sequence[float]) -> None:
        """Move every body to ``pose`` (POSE_NAMES layout)."""
        q = check_pose(pose)
        kp = self.skeleton.keypoint_tuples(q)
        reset = self._reset
        for i, (body, ia, ib, _) in enumerate(self._segments):
            self.capsule_ends[i, 0] = kp[ia]
            self.capsule_ends[i, 1] = kp[ib]
        for body, ia, ib, inverse_length in self._segments:
            pa, pb = kp[ia], kp[ib]
            if ia == ib:
                reset(body, pa, _IDENTITY)
                continue
            # rotation taking +z to the axis; a capsule is symmetric, so use the upward axis
            dx, dy, dz = ((pb[0] - pa[0]) * inverse_length, (pb[1] - pa[1]) * inverse_length,
                          (pb[2] - pa[2]) * inverse_length)
            if dz < 0.0:
                dx, dy, dz = -dx, -dy, -dz
            n = 1.0 / math.sqrt(2.0 + 2.0 * dz)
            reset(body, ((pa[0] + pb[0]) * 0.5, (pa[1] + pb[1]) * 0.5, (pa[2] + pb[2]) * 0.5),
                  (-dy * n, dx * n, 0.0, (1.0 + dz) * n))

    def points(self, pose: Sequence[float]) -> np.ndarray:
        """(6, 3) world positions of the POINT_NAMES at ``pose``."""
        return self.skeleton.points(pose)

    def points_and_velocities(self, pose: Sequence[float], pose_dot: Sequence[float]
                              ) -> tuple[np.ndarray, np.ndarray]:
        """(6, 3) positions and (6, 3) velocities of the POINT_NAMES (exact, complex step)."""
        return self.skeleton.points_and_velocities(pose, pose_dot)
