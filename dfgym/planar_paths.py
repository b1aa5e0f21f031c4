"""Contact-free joint-space paths of the planar arm among a scenario's posts.

:class:`PathDistance` is the length (rad) of the shortest path in configuration space from a
configuration to the goal's configurations that keeps the links' surfaces more than
``clearance`` from the posts: Dijkstra's algorithm (scipy) over the 8-connected cells of a
``grid`` x ``grid`` lattice of the joint limits (joint 1 stops at +-pi: no wrap-around). It is
a navigation potential for the concave scenarios, in which the straight way is blocked (the
end-effector distance, which the dense reward pays, leads into the posts' hollow); the shipped
bank's scenarios are those in which the start has a finite distance
(``scripts/build_planar_bank.py``), and :class:`dfgym.wrappers.PathShaping` shapes training
rewards with it.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse import csgraph

from dfgym._checks import integer, non_negative
from dfgym.distances import capsules_distance, checked_array
from dfgym.planar_scenarios import LINK_HALF_WIDTH, LINK_LENGTH, Q_LIMITS, PlanarScenario, link_surface_distance

PATH_GRID = 120
"""Lattice points per joint of :class:`PathDistance` (cells of about 0.05 rad)."""
PATH_CLEARANCE = 0.01
"""Surface clearance (m) of the lattice's free configurations."""
GOAL_CLEARANCE = 0.02
"""Surface clearance (m) a goal configuration needs to be a target of the paths."""


def goal_configurations(goal) -> list[tuple[float, float]]:
    """The two-link inverse-kinematics solutions (elbow up and down) of the end-effector goal
    (x, y) within the joint limits (q1 wrapped into [-pi, pi])."""
    x, y = goal
    c2 = (x * x + y * y - 2.0 * LINK_LENGTH**2) / (2.0 * LINK_LENGTH**2)
    if abs(c2) > 1.0:
        return []
    solutions = []
    for q2 in (math.acos(c2), -math.acos(c2)):
        q1 = math.atan2(y, x) - math.atan2(LINK_LENGTH * math.sin(q2), LINK_LENGTH * (1.0 + math.cos(q2)))
        q1 = math.remainder(q1, 2.0 * math.pi)
        if all(low <= value <= high for (low, high), value in zip(Q_LIMITS, (q1, q2))):
            solutions.append((q1, q2))
    return solutions


def free_lattice(obstacles, axes, clearance: float = PATH_CLEARANCE) -> np.ndarray:
    """Whether each lattice configuration ``(axes[0][i], axes[1][j])`` keeps the links' surfaces
    more than ``clearance`` (m) from the posts ``obstacles`` ((x, y, radius) each): a bool array."""
    obstacles = np.asarray(obstacles, dtype=np.float64).reshape(-1, 3)
    ends = np.zeros((len(obstacles), 2, 3))
    ends[:, :, :2] = obstacles[:, None, :2]  # a post's axis is vertical: a point in the arm's plane
    post_radii, link_radii = obstacles[:, 2].copy(), np.full(2, LINK_HALF_WIDTH)
    a, b = np.zeros((2, 3)), np.zeros((2, 3))
    free = np.empty((len(axes[0]), len(axes[1])), dtype=bool)
    for i, q1 in enumerate(axes[0]):
        a[1, 0] = b[0, 0] = LINK_LENGTH * math.cos(q1)
        a[1, 1] = b[0, 1] = LINK_LENGTH * math.sin(q1)
        for j, q2 in enumerate(axes[1]):
            b[1, 0] = a[1, 0] + LINK_LENGTH * math.cos(q1 + q2)
            b[1, 1] = a[1, 1] + LINK_LENGTH * math.sin(q1 + q2)
            free[i, j] = capsules_distance(a, b, link_radii, ends, post_radii) > clearance
    return free


class PathDistance:
    """Shortest contact-free joint-space path length (rad) to the end-effector ``goal`` (x, y)
    among the posts ``obstacles`` ((x, y, radius) each) (module docstring); ``distance(q)``
    interpolates it bilinearly between lattice points. It does not depend on the start.

    Targets: the goal configurations clear by :data:`GOAL_CLEARANCE`. Lattice points in contact
    take the value of their nearest free point (in radians); points from which no path leads
    to the goal the largest finite value. ValueError naming the argument for a bad goal,
    obstacles, grid or clearance, and if no goal configuration is a target.
    """

    def __init__(self, goal, obstacles, grid: int = PATH_GRID, clearance: float = PATH_CLEARANCE) -> None:
        goal, obstacles = checked_array("goal", goal, (2,)), checked_array("obstacles", obstacles, (-1, 3))
        if (obstacles[:, 2] <= 0.0).any():
            raise ValueError(f"obstacles: radii must be > 0, got {obstacles[:, 2]}")
        grid, clearance = integer("grid", grid, 2), non_negative("clearance", clearance)
        self.axes = [np.linspace(low, high, grid) for low, high in Q_LIMITS]
        self._low = [float(axis[0]) for axis in self.axes]
        self._step = [float(axis[1] - axis[0]) for axis in self.axes]
        self._last = [grid - 1, grid - 1]
        free = free_lattice(obstacles, self.axes, clearance)
        targets = [self._cell(q) for q in goal_configurations(goal)
                   if link_surface_distance(q, obstacles) > GOAL_CLEARANCE]
        targets = [i * grid + j for i, j in targets if free[i, j]]
        if not targets:
            raise ValueError(f"goal: no configuration reaching {tuple(goal)} clears the posts by {GOAL_CLEARANCE} m")
        lengths = csgraph.dijkstra(self._graph(free), directed=False, indices=targets, min_only=True).reshape(free.shape)
        self.reachable = np.isfinite(lengths)
        """Lattice points from which a contact-free path leads to the goal."""
        lengths[~self.reachable] = lengths[self.reachable].max()
        nearest = ndimage.distance_transform_edt(~free, sampling=self._step, return_distances=False, return_indices=True)
        self.lengths = lengths[tuple(nearest)]
        """Path length (rad) at each lattice point, filled as the class docstring says."""

    def _cell(self, q) -> tuple[int, int]:
        return tuple(min(max(round((float(x) - low) / step), 0), last)
                     for x, low, step, last in zip(q, self._low, self._step, self._last))

    def _graph(self, free: np.ndarray) -> sparse.csr_array:
        """The 8-connected lattice of the free points, edges weighted by their length (rad)."""
        index = np.arange(free.size).reshape(free.shape)
        (n1, n2), rows, cols, weights = free.shape, [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            here = (slice(0, n1 - di), slice(max(0, -dj), n2 - max(0, dj)))
            there = (slice(di, n1), slice(max(0, dj), n2 - max(0, -dj)))
            both = free[here] & free[there]
            rows.append(index[here][both])
            cols.append(index[there][both])
            weights.append(np.full(both.sum(), math.hypot(di * self._step[0], dj * self._step[1])))
        rows, cols, weights = (np.concatenate(x) for x in (rows, cols, weights))
        return sparse.csr_array((weights, (rows, cols)), shape=(free.size, free.size))

    def start_reachable(self, q) -> bool:
        """Whether a contact-free path leads from the lattice point nearest ``q`` to the goal."""
        return bool(self.reachable[self._cell(q)])

    def distance(self, q) -> float:
        """The path length (rad) at ``q``, bilinear between lattice points (clamped to the limits)."""
        if len(q) != 2 or not (math.isfinite(q[0]) and math.isfinite(q[1])):
            raise ValueError(f"q must be 2 finite joint angles, got {q!r}")
        (i, u), (j, v) = (_lattice_coordinate(float(x), low, step, last)
                          for x, low, step, last in zip(q, self._low, self._step, self._last))
        d = self.lengths
        return float((1 - u) * ((1 - v) * d[i, j] + v * d[i, j + 1]) + u * ((1 - v) * d[i + 1, j] + v * d[i + 1, j + 1]))


def _lattice_coordinate(x: float, low: float, step: float, last: int) -> tuple[int, float]:
    """The index of the lattice cell holding ``x`` and the fraction of the cell up to ``x``
    (clamped to the lattice)."""
    u = min(max((x - low) / step, 0.0), float(last))
    i = min(int(u), last - 1)
    return i, u - i


def path_distance(scenario: PlanarScenario) -> PathDistance:
    """The :class:`PathDistance` of ``scenario``'s goal and posts at the default lattice, cached
    per goal and posts (the bank's 250 scenarios fit; PlanarReach-v1's perturbed goals differ
    at each reset, about 30 ms each)."""
    if not isinstance(scenario, PlanarScenario):
        raise ValueError(f"scenario must be a PlanarScenario, got {type(scenario).__name__}")
    return _cached_path_distance(scenario.goal, scenario.obstacles)


@functools.lru_cache(maxsize=256)
def _cached_path_distance(goal: tuple, obstacles: tuple) -> PathDistance:
    return PathDistance(goal, obstacles)
