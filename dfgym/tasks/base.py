"""The interface of a task: what the robot must do in its cell, its goal and when it is done."""

from __future__ import annotations

import numpy as np


class Task:
    """A goal to reach and the rule that ends the episode.

    An env calls :meth:`build` once (after the cell's), then per episode :meth:`begin_episode`
    (after the cell's: it may read the cell's episode) and per step :meth:`status` and
    :meth:`transition`. Subclasses set ``goal_dim`` and keep the goal with :meth:`set_goal`.
    """

    goal_dim: int
    """Size of the observation's ``goal``."""
    cell: type
    """The kind of cell (a :class:`dfgym.cells.base.Cell` subclass) the task works in."""
    goal: np.ndarray
    goal_changed = False
    """Whether :meth:`set_goal` ran since the env last cleared this flag."""
    _world = None
    _marker: int
    """A visual marker body that :meth:`set_goal` moves to :meth:`_marker_position` (if built)."""

    def build(self, world, robot_model, cell) -> None:
        """Create the task's bodies (a goal marker) in ``world``."""
        raise NotImplementedError

    def begin_episode(self, rng: np.random.Generator) -> np.ndarray:
        """Draw the episode from ``rng``, set its goal; return the start configuration q0."""
        raise NotImplementedError

    def set_goal(self, goal: np.ndarray) -> None:
        """Make ``goal`` the current goal and move the goal marker there."""
        self.goal = goal
        self.goal_changed = True
        if self._world is not None:
            self._world.move(self._marker, self._marker_position(goal))

    def _marker_position(self, goal: np.ndarray):
        """Where the goal marker shows ``goal``."""
        raise NotImplementedError

    def goal_observation(self) -> np.ndarray:
        return self.goal.copy()

    def status(self, kin, qd: np.ndarray) -> tuple[float, float, bool]:
        """At kinematics ``kin`` and joint speeds ``qd``: the task error (m, the info's
        ``task_error``), the progress error (m, whose decrease the dense reward pays: the task
        error, or for pose goals the task error plus a weighted orientation error) and whether
        the goal is reached."""
        raise NotImplementedError

    def transition(self, reached: bool, time: float) -> tuple[bool, bool]:
        """After a step at ``time`` (s): (terminated, is_success). Reaching tasks end on success."""
        return reached, reached

    def info(self) -> dict:
        """Task-specific entries of the info dict."""
        return {}
