"""Sections 5-6's cell: a table, the robot's pedestal, a soft balloon and a scripted human.

The layout (:class:`HumanCellLayout`) belongs to the robot that works in the cell (its spec's
``human_cell``): world frame = robot base frame, the table top is the plane z = 0, the floor
at ``floor_z``. The human walks and works on the floor (:mod:`dfgym.sim.human`) following a
script of :mod:`dfgym.sim.human_scripts`, whose geometry (where to stand, the cell's extent)
comes from the layout's ``script_params``; its six points of interest (upper arms, forearms,
torso, head; section 6) are the danger-field points, its 14 capsules what ``min_distance``
is measured to. The balloon waits out of the scene until a task places it
(:meth:`HumanCell.place_balloon`).
"""

from __future__ import annotations

import numpy as np

from dfgym.cells.base import Cell
from dfgym.robots.spec import HumanCellLayout
from dfgym.sim.human import Human
from dfgym.sim.human_scripts import make_script

_AWAY = (0.0, 0.0, -20.0)  # where the balloon waits until it is placed


class HumanCell(Cell):
    """The cell of ``layout`` with a human on ``human_script`` (default: the layout's script for
    ``task``) with keyword ``human_params`` over the layout's geometry for that script."""

    n_points = 6

    def __init__(self, layout: HumanCellLayout, task: str, human_script: str | None = None,
                 human_params: dict | None = None) -> None:
        self.layout = layout
        if human_script is None and task not in layout.scripts:
            raise ValueError(f"no default human_script for task {task!r} in this layout (it has one for "
                             f"{', '.join(layout.scripts)}); pass human_script")
        self.human_script = layout.scripts[task] if human_script is None else human_script
        self.human_params = {**layout.script_params.get(self.human_script, {}), **(human_params or {})}
        make_script(self.human_script, np.random.default_rng(0), **self.human_params)  # validate early
        self.camera = dict(layout.camera)

    def build(self, world, arm) -> None:
        layout = self.layout
        self._world = world
        self.table = world.create_box(rgba=(0.55, 0.45, 0.35, 1.0), **layout.table)
        self.pedestal = world.create_box(rgba=(0.3, 0.3, 0.3, 1.0), **layout.pedestal)
        for link in arm.links:  # the links that stand in the pedestal (the base, link 1's capsule)
            if world.link_distance(arm.body, link, self.pedestal) < 0.0:
                world.disable_collision(arm.body, link, self.pedestal)
        self.human = Human(world, floor_z=layout.floor_z)
        self.balloon = world.create_sphere(layout.balloon_radius, _AWAY, rgba=(0.9, 0.1, 0.1, 0.8))
        world.set_contact_dynamics(self.balloon, layout.balloon_stiffness, layout.balloon_damping)
        self.contact_kinds = {self.table: "environment", self.pedestal: "environment", self.balloon: "balloon",
                              **dict.fromkeys(self.human.body_ids, "human")}

    def begin_episode(self, rng) -> None:
        self._script = make_script(self.human_script, rng, **self.human_params)

    _contact_possible = True

    def points(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.human.update(*self._script(t), place=self._contact_possible)

    def set_contact_possible(self, possible: bool) -> None:
        self._contact_possible = possible

    def sync(self) -> None:
        self.human.sync()

    def capsules(self) -> tuple[np.ndarray, np.ndarray]:
        return self.human.capsule_ends, self.human.capsule_radii

    def place_balloon(self) -> None:
        """Put the balloon on the table under the first cycle goal."""
        self._world.move(self.balloon, self.layout.balloon_position)
