"""Section 4's task: bring the planar arm's end effector to a goal (x, y) and stop there.

Start and goal are those of the posts cell's episode scenario
(:attr:`dfgym.cells.posts.PostsCell.episode`). Success: end-effector error below
``SUCCESS_TOLERANCE`` at an end-effector speed below ``SUCCESS_SPEED`` (the arm stops at the
goal, not swings through it; the passivity controller arrives at about 2 mm/s).
"""

from __future__ import annotations

import math

import numpy as np

from dfgym.cells.posts import PostsCell
from dfgym.tasks.base import Task

SUCCESS_TOLERANCE = 0.02
"""End-effector position error (m) below which the planar task counts as reached..."""
SUCCESS_SPEED = 0.05
"""...if the end effector is slower than this (m/s)."""


class ReachPoint(Task):
    """Reach the cell's scenario goal (x, y) from its start configuration."""

    goal_dim = 2
    cell = PostsCell

    def build(self, world, robot_model, cell) -> None:
        self._world, self._cell = world, cell
        self.goal = np.array(cell.scenario.goal, dtype=np.float64)
        self._marker = world.create_marker(0.05, position=(*cell.scenario.goal, 0.0), rgba=(0.1, 0.8, 0.2, 0.6))

    def begin_episode(self, rng) -> np.ndarray:
        episode = self._cell.episode
        self.set_goal(np.array(episode.goal, dtype=np.float64))
        return np.array(episode.start_q, dtype=np.float64)

    def _marker_position(self, goal: np.ndarray):
        return (*goal, 0.0)

    def status(self, kin, qd) -> tuple[float, float, bool]:
        offset = kin.ee_position[:2] - self.goal
        error = math.sqrt(offset @ offset)
        if error >= SUCCESS_TOLERANCE:
            return error, error, False
        velocity = kin.ee_jacobian[:2] @ qd
        return error, error, math.sqrt(velocity @ velocity) < SUCCESS_SPEED
