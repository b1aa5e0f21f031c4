"""Reach a random reachable pose (position and orientation) in the human cell.

The goal is the end-effector pose of a random configuration drawn in the robot's
:class:`dfgym.cells.human.ReachRegion`. Success: position error below
``POSITION_TOLERANCE`` and orientation error below ``ORIENTATION_TOLERANCE``. The dense
reward pays the decrease of the pose error, position error + ``ORIENTATION_WEIGHT`` x angle.
"""

from __future__ import annotations

import math

import numpy as np

from dfgym._jit import njit
from dfgym.cells.human import HumanCell
from dfgym.rotations import quaternion_from_matrix, quaternion_of
from dfgym.tasks.base import Task

POSITION_TOLERANCE = 0.01
ORIENTATION_TOLERANCE = 0.05
ORIENTATION_WEIGHT = POSITION_TOLERANCE / ORIENTATION_TOLERANCE
"""Metres of pose error per radian of orientation error (0.2 m/rad): an orientation error at its
tolerance weighs as much as a position error at its own."""
MAX_DRAWS = 100_000
"""Configurations drawn for one reach goal before the region is declared infeasible."""


class PoseTask(Task):
    """A goal pose (x, y, z and a unit quaternion x, y, z, w) with a marker at its position."""

    goal_dim = 7
    cell = HumanCell

    def build(self, world, robot_model, cell) -> None:
        self._world, self._robot, self._cell = world, robot_model, cell
        layout = cell.layout
        self.goal = np.array([*layout.cycle_goals[0], *layout.cycle_orientation])
        self._marker = world.create_marker(0.02, layout.cycle_goals[0], rgba=(0.1, 0.8, 0.2, 0.6))

    def _marker_position(self, goal: np.ndarray):
        return goal[:3]

    def status(self, kin, qd) -> tuple[float, float, bool]:
        position_error, angle = _pose_error(kin.ee_position, kin.ee_rotation, self.goal)
        return (position_error, position_error + ORIENTATION_WEIGHT * angle,
                position_error < POSITION_TOLERANCE and angle < ORIENTATION_TOLERANCE)


class ReachPose(PoseTask):
    """Reach the pose of a random configuration of the cell's reach region, from near its start."""

    def begin_episode(self, rng) -> np.ndarray:
        region, model = self._cell.layout.reach, self._robot
        q0 = np.array(region.start) + rng.uniform(-region.start_noise, region.start_noise, size=model.nq)
        for _ in range(MAX_DRAWS):
            q = rng.uniform(model.q_lower, model.q_upper)
            q = q * region.joint_fraction if region.centre is None else (
                region.centre + (q - region.centre) * np.asarray(region.joint_fraction))
            kin = model.kinematics(q)
            x, y, z = kin.ee_position
            if (region.height[0] < z < region.height[1] and region.radius[0] < np.hypot(x, y) < region.radius[1]
                    and kin.a[1:, 2].min() > region.clearance and x > region.x_min
                    and abs(q[region.wrist_joint]) > region.wrist_margin):
                self.set_goal(np.array([x, y, z, *rotation_quaternion(kin.ee_rotation)]))
                return q0
        raise ValueError(f"no reach goal in {MAX_DRAWS} draws: the reach region {region} is (nearly) infeasible")


def quaternion_error(q: np.ndarray, q_goal: np.ndarray) -> float:
    """Angle (rad) between two unit quaternions (x, y, z, w)."""
    return _quaternion_angle(*(float(x) for x in q), np.ascontiguousarray(q_goal, dtype=np.float64))


def rotation_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix, with w >= 0."""
    return np.array(quaternion_from_matrix(rotation))


@njit
def _quaternion_angle(x, y, z, w, q_goal) -> float:
    """Angle (rad) between the unit quaternions (x, y, z, w) and ``q_goal``."""
    dot = abs(x * q_goal[0] + y * q_goal[1] + z * q_goal[2] + w * q_goal[3])
    return 2.0 * math.acos(min(1.0, dot))


@njit
def _pose_error(position, rotation, goal) -> tuple[float, float]:
    """Position error (m) and orientation error (rad) of a pose against ``goal`` (x, y, z, quaternion)."""
    dx, dy, dz = position[0] - goal[0], position[1] - goal[1], position[2] - goal[2]
    x, y, z, w = quaternion_of(rotation)
    return math.sqrt(dx * dx + dy * dy + dz * dz), _quaternion_angle(x, y, z, w, goal[3:])
