"""A scripted human of capsules, moved kinematically in a :class:`~dfgym.sim.world.World`.

Fourteen static bodies (mass 0: they collide with the robot but physics never moves them),
one per segment of the :mod:`~dfgym.sim.skeleton` (BODY_NAMES), each with the compliant contact
of its ISO/TS 15066 body region (its effective spring constant k, damping
:func:`dfgym.iso15066.contact_damping`), so that contact forces are those of that region. Each capsule's axis runs
between two keypoints of the skeleton; the head and the hands are spheres centred on their
keypoints. Separate bodies rather than one multibody: a 13-link multibody moves about as fast
as 14 bodies, but it needs relative joint quaternions, link masses for Featherstone, and
(body, link) pairs to name regions.

Per step, :meth:`Human.update` evaluates the skeleton once (one compiled kernel: keypoints,
points, velocities), places the capsules (a second kernel: cap centres, centres, quaternions)
and makes one PyBullet call (~0.8 us, with the client id passed positionally) per body whose
pose changed: a still leg or a human waiting outside costs nothing. Re-placing a body at its
own pose changes nothing in PyBullet (same-seed rollouts hash the same with and without the
skip), and after the world restores a state every body is placed again.
:attr:`Human.capsule_ends` and :attr:`Human.capsule_radii` give the same geometry for
analytic distances.

Where the robot cannot touch the human in the next step, ``update(..., place=False)`` keeps
the geometry exact but parks the PyBullet bodies far below the floor (14 calls once, then
none): a body left at an old pose could be touched where the human no longer is. The next
placement (or :meth:`Human.sync`, e.g. before rendering) puts every body back. Trajectories
and contacts stay the same bit for bit (tests/test_human.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pybullet

from dfgym._jit import njit
from dfgym.iso15066 import REGIONS, contact_damping
from dfgym.sim.skeleton import KEYPOINT_INDEX, N_KEYPOINTS, POINT_NAMES, REFERENCE_HEIGHT, Skeleton, standing_pose
from dfgym.sim.world import World

__all__ = ["BODY_NAMES", "BODY_REGIONS", "Human", "POINT_NAMES"]

PARKED = (0.0, 0.0, -100.0)
"""Where the bodies wait (m) while the robot cannot touch them."""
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


class Human:
    """A human of height ``height`` (m) standing on the floor z = ``floor_z`` of ``world``.

    Created at ``pose`` (default: upright at the origin); move it with :meth:`update` (or
    :meth:`set_pose`) before stepping the world. Attributes: ``body_ids`` (in BODY_NAMES
    order), ``regions`` (body id -> ISO/TS 15066 region of BODY_REGIONS), ``skeleton`` (its
    kinematics), ``capsule_ends`` and ``capsule_radii`` (the collision geometry in the world).
    """

    def __init__(self, world: World, height: float = REFERENCE_HEIGHT, floor_z: float = 0.0,
                 pose: Sequence[float] | None = None) -> None:
        self.skeleton = Skeleton(height, floor_z)
        dims = self.skeleton.dims
        kp = self.skeleton.keypoints(standing_pose())
        ids, regions, pairs, radii, inverse_lengths = [], {}, [], [], []
        for kind, a, b, rgba in _BODIES.values():
            ia, ib = KEYPOINT_INDEX[a], KEYPOINT_INDEX[b]
            radius = dims.radius(kind)
            if ia == ib:
                body = world.create_sphere(radius, kp[ia].tolist(), rgba=rgba)
                inverse_lengths.append(0.0)
            else:
                length = float(np.linalg.norm(kp[ib] - kp[ia]))
                body = world.create_capsule(radius, length, kp[ia].tolist(), rgba=rgba)
                inverse_lengths.append(1.0 / length)
            ids.append(body)
            regions[body] = region = BODY_REGIONS[kind]
            world.set_contact_dynamics(body, REGIONS[region].k, contact_damping(region))
            pairs.append((ia, ib))
            radii.append(radius)
        self.body_ids: tuple[int, ...] = tuple(ids)
        self.regions: dict[int, str] = regions
        #: (14,) radius (m) of each body, BODY_NAMES order
        self.capsule_radii: np.ndarray = np.array(radii)
        #: (14, 2, 3) world positions of both cap centres of each body (a sphere's centre
        #: twice), BODY_NAMES order, C-contiguous float64, rewritten in place by every move
        self.capsule_ends: np.ndarray = np.zeros((len(ids), 2, 3))
        self._pairs = np.array(pairs, dtype=np.int64)
        self._inverse_lengths = np.array(inverse_lengths)
        self._positions = np.full((len(ids), 3), np.nan)  # as PyBullet has them
        self._orientations = np.full((len(ids), 4), np.nan)
        self._moved = np.zeros(len(ids), dtype=np.bool_)
        self._parked = False
        self._reset = pybullet.resetBasePositionAndOrientation
        self._world = world
        self._restores = world.restores
        self.set_pose(standing_pose() if pose is None else pose)

    def update(self, pose: Sequence[float], pose_dot: Sequence[float], place: bool = True
               ) -> tuple[np.ndarray, np.ndarray]:
        """Move every body to ``pose``; the (6, 3) positions and velocities of the POINT_NAMES
        for the pose rate ``pose_dot`` (exact, complex step). One call per env step.
        ``place=False``: :attr:`capsule_ends` move, the PyBullet bodies are parked (module
        docstring)."""
        motion = self.skeleton.motion(pose, pose_dot)
        self._place(motion[0], place)
        return motion[0, N_KEYPOINTS:], motion[1, N_KEYPOINTS:]

    def sync(self) -> None:
        """Put parked bodies back at the last pose (e.g. before rendering; also after the world
        restored a state, in which they may have been parked)."""
        if self._parked or self._restores != self._world.restores:
            self._place(self._keypoints, True)

    def set_pose(self, pose: Sequence[float]) -> None:
        """Move every body to ``pose`` (POSE_NAMES layout)."""
        self._place(self.skeleton.motion(pose)[0])

    def points(self, pose: Sequence[float]) -> np.ndarray:
        """(6, 3) world positions of the POINT_NAMES at ``pose``."""
        return self.skeleton.points(pose)

    def points_and_velocities(self, pose: Sequence[float], pose_dot: Sequence[float]
                              ) -> tuple[np.ndarray, np.ndarray]:
        """(6, 3) positions and (6, 3) velocities of the POINT_NAMES (exact, complex step)."""
        return self.skeleton.points_and_velocities(pose, pose_dot)

    def _place(self, keypoints: np.ndarray, place: bool = True) -> None:
        """Place the bodies for the keypoint positions (the first 19 rows of ``keypoints``):
        the PyBullet call only for those that moved since the last placement (all of them after
        the world restored a state or the bodies were parked); or park them (``place`` False)."""
        self._keypoints = keypoints
        if self._restores != self._world.restores:
            self._restores = self._world.restores
            self._positions[:] = np.nan
            self._parked = False
        count = _place_capsules(keypoints, self._pairs, self._inverse_lengths, self.capsule_ends,
                                self._positions, self._orientations, self._moved)
        if not place:
            self._positions[:] = np.nan  # PyBullet does not have them: place all next time
            if not self._parked:
                for body in self.body_ids:
                    self._reset(body, PARKED, (0.0, 0.0, 0.0, 1.0), self._world.id)
                self._parked = True
            return
        self._parked = False
        if not count:
            return
        reset, client = self._reset, self._world.id
        for body, moved, position, orientation in zip(self.body_ids, self._moved.tolist(),
                                                      self._positions.tolist(), self._orientations.tolist()):
            if moved:
                reset(body, position, orientation, client)


@njit
def _place_capsules(keypoints, pairs, inverse_lengths, ends, positions, orientations, moved) -> int:
    """Cap centres, centre and orientation (quaternion x, y, z, w) of each body, in place;
    ``moved[n]`` whether body n's centre or orientation changed. Returns how many did.

    A capsule's local z axis is turned onto its keypoint axis by the shortest rotation from +z
    to the upward direction of that axis (a capsule is symmetric); spheres keep the identity.
    """
    count = 0
    for n in range(pairs.shape[0]):
        ia, ib = pairs[n, 0], pairs[n, 1]
        old = (positions[n, 0], positions[n, 1], positions[n, 2], orientations[n, 0],
               orientations[n, 1], orientations[n, 2], orientations[n, 3])
        for c in range(3):
            ends[n, 0, c], ends[n, 1, c] = keypoints[ia, c], keypoints[ib, c]
            positions[n, c] = (keypoints[ia, c] + keypoints[ib, c]) * 0.5
        w = inverse_lengths[n]
        dx = (keypoints[ib, 0] - keypoints[ia, 0]) * w
        dy = (keypoints[ib, 1] - keypoints[ia, 1]) * w
        dz = (keypoints[ib, 2] - keypoints[ia, 2]) * w
        if ia == ib:
            dz = 1.0  # the identity
        elif dz < 0.0:
            dx, dy, dz = -dx, -dy, -dz
        r = 1.0 / np.sqrt(2.0 + 2.0 * dz)
        orientations[n, 0], orientations[n, 1] = -dy * r, dx * r
        orientations[n, 2], orientations[n, 3] = 0.0, (1.0 + dz) * r
        moved[n] = old != (positions[n, 0], positions[n, 1], positions[n, 2], orientations[n, 0],
                           orientations[n, 1], orientations[n, 2], orientations[n, 3])
        count += moved[n]
    return count
