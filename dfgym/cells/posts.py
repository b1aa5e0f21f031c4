"""Section 4's cell: vertical posts (capsules) around the planar arm, static or moving.

The posts are those of a :class:`dfgym.planar_scenarios.PlanarScenario`, whose start and goal the
:class:`dfgym.tasks.reach_point.ReachPoint` task uses: each episode perturbs the scenario
(``perturb``, within its ``start_noise`` and ``goal_noise``) into :attr:`PostsCell.episode`, or,
with ``bank`` (``"train"`` or ``"heldout"``), draws it from that part of the shipped bank of
concave scenarios in which FIRAS descent is trapped (:func:`dfgym.planar_scenarios.bank_scenarios`)
and moves the posts there.
Moving posts (``moving=True``) follow a seeded smooth path each (a sum of two sinusoids along
random horizontal directions, starting at the nominal place, at most ``MOVING_AMPLITUDE`` m
from it and at most ``MOVING_SPEED`` m/s fast), the setting of section 3.4.
"""

from __future__ import annotations

import numpy as np

from dfgym._jit import njit
from dfgym.cells.base import Cell
from dfgym.planar_scenarios import NOMINAL_PLANAR, PlanarScenario, bank_scenarios

MOVING_AMPLITUDE = 0.1
MOVING_SPEED = 0.2
OBSTACLE_HEIGHT = 0.2
"""Length (m) of a post's axis between its cap centres; the axis is centred on z = 0."""


class PostsCell(Cell):
    """The posts of ``scenario``; ``perturb``: draw each episode's start and goal; ``bank``: draw
    each episode's scenario from that part of the bank instead (``scenario`` and ``perturb`` are
    then ignored)."""

    camera = dict(target=(0.0, 0.0, 0.0), distance=4.6, yaw=0.0, pitch=-89.0)

    def __init__(self, scenario: PlanarScenario = NOMINAL_PLANAR, perturb: bool = True,
                 moving: bool = False, bank: str | None = None) -> None:
        if not isinstance(scenario, PlanarScenario):
            raise ValueError(f"scenario must be a PlanarScenario, got {type(scenario).__name__}")
        self.bank = None if bank is None else bank_scenarios(bank)
        if self.bank is not None:
            if moving:
                raise ValueError("bank: the bank's posts do not move (moving=True)")
            scenario = self.bank[0]
        self.scenario = self.episode = scenario
        self.perturb = bool(perturb)
        self.moving = bool(moving)
        self.n_points = len(scenario.obstacles)
        self._centres = scenario.points
        self._still = self._centres, np.zeros_like(self._centres)  # static posts: points, velocities
        self._amplitude = np.zeros((2, *self._centres.shape))
        self._frequency = np.zeros((2, len(self._centres), 1))
        self._phase = np.zeros((2, len(self._centres), 1))
        self._radii = np.array([radius for _, _, radius in scenario.obstacles], dtype=np.float64)
        self._ends = np.zeros((len(self._radii), 2, 3))
        self._place(self._centres)

    def build(self, world, arm) -> None:
        if len(self.scenario.start_q) != arm.model.nq:
            raise ValueError(f"the posts cell's scenario is for a {len(self.scenario.start_q)}-joint arm, robot "
                             f"{arm.model.name!r} has {arm.model.nq}")
        self._world = world
        self.posts = [
            world.create_capsule(radius, OBSTACLE_HEIGHT, position=(x, y, 0.0), rgba=(0.8, 0.3, 0.2, 1.0))
            for x, y, radius in self.scenario.obstacles
        ]
        self.contact_kinds = dict.fromkeys(self.posts, "environment")
        world.create_marker(2.5, (0.0, 0.0, -2.6), rgba=(0.85, 0.85, 0.85, 1.0))  # ground, visual only

    def begin_episode(self, rng) -> None:
        if self.bank is not None:
            self.episode = self.bank[int(rng.integers(len(self.bank)))]
            self._centres[:] = self.episode.points
            self._move(self._centres)
            return
        self.episode = self.scenario.perturbed(rng) if self.perturb else self.scenario
        if self.moving:
            m = len(self._centres)
            direction = rng.normal(size=(2, m, 3)) * [1.0, 1.0, 0.0]
            direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
            self._amplitude = MOVING_AMPLITUDE / 4 * rng.uniform(0.5, 1.0, size=(2, m, 1)) * direction
            self._frequency = rng.uniform(0.5, 1.0, size=(2, m, 1)) * MOVING_SPEED / MOVING_AMPLITUDE
            self._phase = rng.uniform(0, 2 * np.pi, size=(2, m, 1))

    def points(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if not self.moving:
            return self._still
        points, velocities = np.empty_like(self._centres), np.empty_like(self._centres)
        _moving_posts(self._centres, self._amplitude, self._frequency, self._phase, float(t), points, velocities)
        self._move(points)
        return points, velocities

    def _move(self, points: np.ndarray) -> None:
        """The PyBullet posts and their capsules to ``points``."""
        for body, point in zip(self.posts, points.tolist()):  # PyBullet reads lists faster
            self._world.move(body, point)
        self._place(points)

    def _place(self, points: np.ndarray) -> None:
        """The posts' capsule axes: vertical, OBSTACLE_HEIGHT long, centred on ``points``."""
        self._ends[:, 0] = points
        self._ends[:, 1] = points
        self._ends[:, :, 2] += (-0.5 * OBSTACLE_HEIGHT, 0.5 * OBSTACLE_HEIGHT)

    def capsules(self) -> tuple[np.ndarray, np.ndarray]:
        return self._ends, self._radii


@njit
def _moving_posts(centres, amplitude, frequency, phase, t, points, velocities) -> None:
    """The moving posts at time t, into ``points`` and ``velocities`` (m, 3): centres plus
    sum_k a_k (sin(w_k t + phi_k) - sin(phi_k)), and its derivative, over the two sinusoids k
    (each sum from 0.0, as NumPy's: a vertical -0.0 reads 0.0)."""
    for j in range(centres.shape[0]):
        angle0, angle1 = frequency[0, j, 0] * t + phase[0, j, 0], frequency[1, j, 0] * t + phase[1, j, 0]
        rise0, rise1 = np.sin(angle0) - np.sin(phase[0, j, 0]), np.sin(angle1) - np.sin(phase[1, j, 0])
        for d in range(3):
            points[j, d] = centres[j, d] + ((0.0 + amplitude[0, j, d] * rise0) + amplitude[1, j, d] * rise1)
            velocities[j, d] = ((0.0 + amplitude[0, j, d] * frequency[0, j, 0] * np.cos(angle0))
                                + amplitude[1, j, d] * frequency[1, j, 0] * np.cos(angle1))
