"""The interface of a cell: the scene a robot works in (obstacles, a human, furniture)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from dfgym.sim.arm import SimArm
    from dfgym.sim.world import World


CONTACT_KINDS = ("human", "balloon", "environment")
"""What the robot can touch: a human body, the soft balloon of section 6, or anything else of
the cell (posts, table, pedestal)."""


class Cell:
    """Bodies around the robot, the danger-field points among them and their collision capsules.

    An env calls :meth:`build` once (after the robot is loaded), then per episode
    :meth:`begin_episode` (before the task's) and per physics step :meth:`points`.
    Subclasses set ``n_points`` and ``camera`` and, in :meth:`build`, ``contact_kinds``: every
    body they create that the robot can touch, by kind (:data:`CONTACT_KINDS`). Any contact of
    the robot with another body is a collision (``info["cost_collision"]``); its force is
    reported per kind.
    """

    n_points: int
    """Number of danger-field points (the observation's ``points``)."""
    camera: dict = {}
    """Keyword arguments of :meth:`dfgym.sim.world.World.render` that frame the cell."""
    human = None
    """The cell's :class:`dfgym.sim.human.Human`, or None."""
    contact_kinds: dict[int, str]
    """Body id -> one of :data:`CONTACT_KINDS`, for every body of the cell with a collision shape."""

    def build(self, world: World, arm: SimArm) -> None:
        """Create the cell's bodies in ``world``."""
        raise NotImplementedError

    def begin_episode(self, rng: np.random.Generator) -> None:
        """Draw the episode's variations from ``rng`` (the env's ``np_random``)."""

    def points(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Move the cell's kinematic bodies to time ``t`` (s); the danger-field points (m, 3)
        and their velocities (m, 3)."""
        raise NotImplementedError

    def set_contact_possible(self, possible: bool) -> None:
        """Whether the robot can touch the cell's kinematic bodies in the next step (the env
        tells after each reset and step); a cell may leave them out of the physics while not."""

    def sync(self) -> None:
        """Put every body where it is now, e.g. before rendering."""

    def capsules(self) -> tuple[np.ndarray, np.ndarray]:
        """The collision capsules ``min_distance`` is measured to, at the last :meth:`points`:
        ends (K, 2, 3) and radii (K,)."""
        raise NotImplementedError
