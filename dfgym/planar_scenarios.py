"""Scenarios of the planar case study (paper section 4, Fig. 2b and Fig. 3).

A :class:`PlanarScenario` is a start configuration, an end-effector goal and a set of vertical
posts (the physical obstacles; their centres are the danger-field points) for the planar
2-DOF arm of eq 16 (two 1 m links, base at the origin, links 4 cm wide). :data:`NOMINAL_PLANAR`
is arranged so that steepest descent on the FIRAS potential of eq 17 stops in a local minimum
between start and goal while the passivity controller of eq 9 reaches the goal; the evidence
(and the choice of :data:`DEFAULT_EPS`) is printed by ``scripts/design_planar_scenario.py``.
:func:`draw_concave_scenario` draws scenarios of the same kind; :func:`bank_scenarios` reads the
shipped bank of drawn scenarios in which FIRAS descent was verified trapped
(``scripts/build_planar_bank.py``), split into disjoint training and held-out parts.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, replace

import numpy as np

from dfgym._assets import asset_path
from dfgym.distances import capsules_distance

LINK_LENGTH = 1.0
"""Length of each link of the planar arm (m)."""
LINK_HALF_WIDTH = 0.02
"""Radius of the links' collision capsules (m), as in ``assets/planar_2dof.urdf``."""
Q_LIMITS = ((-math.pi, math.pi), (-2.9, 2.9))
"""Joint limits of the planar arm (rad), as in ``assets/planar_2dof.urdf``."""
BASE_CLEARANCE = 0.15
"""Obstacle surfaces must stay this far from the base (m)."""
MAX_GOAL_RADIUS = 1.95
"""Goals farther from the base than this are rejected (m; the reach is 2 m)."""
MIN_GOAL_RADIUS = 2.0 * LINK_LENGTH * math.cos(Q_LIMITS[1][1] / 2.0) + 0.01
"""Goals nearer the base than this are rejected (m): |q2| <= 2.9 rad cannot fold the arm closer
than 2 cos(1.45) = 0.242 m; 1 cm of margin."""

FIRAS_SDF_THRESHOLD = 5.0
"""SDF_t of eq 17: the FIRAS repulsion acts where the per-point SDF_j >= SDF_t."""


def link_surface_distance(q, obstacles) -> float:
    """Smallest distance (m) between the arm's surface at ``q`` and the obstacles' surfaces.

    Arm surface: the wire-model segments widened by :data:`LINK_HALF_WIDTH` (the URDF's
    capsules); obstacle surface: the post of the given radius (its axis is vertical, so in the
    arm's plane it is a circle). Negative values are penetration depths. The same closed form
    as the env's ``info["min_distance"]`` (:mod:`dfgym.distances`).
    """
    obstacles = np.asarray(obstacles, dtype=np.float64).reshape(-1, 3)
    elbow, tip = _elbow_and_tip(q)
    a, b = np.array([(0.0, 0.0, 0.0), (*elbow, 0.0)]), np.array([(*elbow, 0.0), (*tip, 0.0)])
    centres = np.zeros((len(obstacles), 2, 3))
    centres[:, :, :2] = obstacles[:, None, :2]
    return float(capsules_distance(a, b, np.full(2, LINK_HALF_WIDTH), centres, obstacles[:, 2].copy()))


def _elbow_and_tip(q) -> tuple[np.ndarray, np.ndarray]:
    """The elbow and the end effector (x, y) of the planar arm at ``q`` (eq 16's geometry)."""
    q1, q12 = float(q[0]), float(q[0]) + float(q[1])
    elbow = LINK_LENGTH * np.array([math.cos(q1), math.sin(q1)])
    return elbow, elbow + LINK_LENGTH * np.array([math.cos(q12), math.sin(q12)])


@dataclass(frozen=True)
class PlanarScenario:
    """Start, goal and obstacles (posts) of a planar reaching task (section 4).

    ``start_q``: start configuration (rad), zero velocity. ``goal``: end-effector goal (x, y)
    (m). ``obstacles``: (x, y, radius) of vertical posts (capsules) (m). The env perturbs ``start_q``
    uniformly within +- ``start_noise`` (rad) per joint and the goal uniformly within a disc of
    radius ``goal_noise`` (m); see :meth:`perturbed`. Validation guarantees that every such
    perturbation is again a valid scenario.
    """

    start_q: tuple[float, float]
    goal: tuple[float, float]
    obstacles: tuple[tuple[float, float, float], ...]
    start_noise: float = 0.0
    goal_noise: float = 0.0

    def __post_init__(self) -> None:
        start_q = _real_tuple("start_q", self.start_q, 2)
        goal = _real_tuple("goal", self.goal, 2)
        try:
            obstacles = tuple(_real_tuple("obstacles", o, 3) for o in self.obstacles)
        except TypeError:
            raise ValueError(f"obstacles must be a sequence of (x, y, radius), got {self.obstacles!r}") from None
        start_noise = _real_tuple("start_noise", (self.start_noise,), 1)[0]
        goal_noise = _real_tuple("goal_noise", (self.goal_noise,), 1)[0]
        for name, value in (("start_noise", start_noise), ("goal_noise", goal_noise)):
            if value < 0.0:
                raise ValueError(f"{name} must be >= 0, got {value}")
        for j, ((low, high), value) in enumerate(zip(Q_LIMITS, start_q)):
            if not low + start_noise <= value <= high - start_noise:
                raise ValueError(
                    f"start_q[{j}] = {value} +- start_noise = {start_noise} leaves the joint limits [{low}, {high}]"
                )
        radius = math.hypot(*goal)
        if not MIN_GOAL_RADIUS + goal_noise <= radius <= MAX_GOAL_RADIUS - goal_noise:
            raise ValueError(
                f"goal {goal} (+- goal_noise = {goal_noise}) is unreachable: its distance from the base, "
                f"{radius:.3f} m, must lie in [{MIN_GOAL_RADIUS:.3f}, {MAX_GOAL_RADIUS}] m"
            )
        for i, (x, y, r) in enumerate(obstacles):
            if r <= 0.0:
                raise ValueError(f"obstacles[{i}] radius must be > 0, got {r}")
            if math.hypot(x, y) - r < BASE_CLEARANCE:
                raise ValueError(f"obstacles[{i}] = {(x, y, r)} overlaps the base (within {BASE_CLEARANCE} m of the origin)")
            if math.hypot(x - goal[0], y - goal[1]) - r <= goal_noise:
                raise ValueError(f"obstacles[{i}] = {(x, y, r)} covers the goal {goal} (+- goal_noise = {goal_noise})")
        if obstacles:
            # A joint offset of at most start_noise moves no arm point more than 3 start_noise
            # (2 m lever for q1, 1 m for q2), so this clearance covers every perturbed start.
            clearance = link_surface_distance(start_q, obstacles)
            if clearance <= 3.0 * start_noise:
                raise ValueError(
                    f"obstacles overlap the start configuration's links: surface clearance {clearance:.3f} m, "
                    f"needs > 3 start_noise = {3.0 * start_noise:.3f} m"
                )
        for name, value in (("start_q", start_q), ("goal", goal), ("obstacles", obstacles),
                            ("start_noise", start_noise), ("goal_noise", goal_noise)):
            object.__setattr__(self, name, value)

    @property
    def points(self) -> np.ndarray:
        """Danger-field points (m, 3): the obstacle centres in the arm's plane z = 0."""
        centres = np.array([o[:2] for o in self.obstacles], dtype=np.float64).reshape(-1, 2)
        return np.concatenate([centres, np.zeros((len(centres), 1))], axis=1)

    def perturbed(self, rng: np.random.Generator) -> PlanarScenario:
        """The scenario with start and goal drawn from ``rng`` (noise-free result).

        Draws, in this order: ``rng.uniform(-start_noise, start_noise, 2)`` added to ``start_q``,
        then a goal offset uniform in the disc of radius ``goal_noise`` (radius
        ``goal_noise * sqrt(u)``, angle ``2 pi v``, from ``rng.uniform(size=2)``).
        """
        dq = rng.uniform(-self.start_noise, self.start_noise, 2)
        u, v = rng.uniform(size=2)
        rho, phi = self.goal_noise * math.sqrt(u), 2.0 * math.pi * v
        return replace(
            self,
            start_q=(self.start_q[0] + float(dq[0]), self.start_q[1] + float(dq[1])),
            goal=(self.goal[0] + rho * math.cos(phi), self.goal[1] + rho * math.sin(phi)),
            start_noise=0.0,
            goal_noise=0.0,
        )


def _real_tuple(name: str, value, size: int) -> tuple[float, ...]:
    try:
        out = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} real numbers, got {value!r}") from None
    if len(out) != size or not all(math.isfinite(x) for x in out):
        raise ValueError(f"{name} must be {size} finite real numbers, got {value!r}")
    return out


POST_RADIUS = 0.068
"""Radius (m) of the nominal scenario's posts, and of every drawn one's."""

NOMINAL_PLANAR = PlanarScenario(
    start_q=(-2.795, 1.568),
    goal=(0.578, -1.081),
    obstacles=((0.216, -1.429, POST_RADIUS), (0.225, -1.281, POST_RADIUS), (0.122, -1.174, POST_RADIUS)),
    start_noise=0.1,
    goal_noise=0.05,
)
"""Section 4's case study: an arc of three posts (13.6 cm across) between the start (end
effector at (-0.60, -1.28)) and the goal, concave towards the start. At DEFAULT_EPS, FIRAS
steepest descent stops at a local minimum 0.20 m from the goal (gradient norm 2e-7), although
the goal is a global minimum of the FIRAS potential (U_rep = 0 in the elbow-down goal
configuration, every SDF_j < SDF_t). The passivity controller reaches 2 cm at 48 s in the
elbow-up goal configuration, whose link 2 passes 8.0 cm from a post: the smallest surface
distance of the run. Over 50 seeded perturbations the trap holds in all (FIRAS error >= 0.156 m)
and the passivity controller reaches 2 cm in all (at most 51.5 s), never closer than 5.3 cm."""

DEFAULT_EPS = 0.1
"""eps of eq 1-2 for the planar envs. Evidence (scripts/design_planar_scenario.py): for
eps >= 0.3 the per-point SDF hardly reaches SDF_t = 5, so the FIRAS baseline has no repulsion and
no trap; for 1e-3 <= eps <= 0.1 FIRAS is trapped (error 0.20 m at 0.1 to 0.38 m at 1e-3) and the
passivity controller reaches the goal with the same 8.0-8.2 cm clearance, but the DDF damping
grows as eps falls, so the time to 2 cm grows from 48 s (0.1) to 65 s (1e-3). 0.1 is the
largest eps that keeps the trap, hence the fastest convergence."""



def draw_concave_scenario(rng: np.random.Generator) -> PlanarScenario | None:
    """Three posts of :data:`POST_RADIUS` on an arc between the start's end effector and the
    goal, concave towards the start (the arm coming from the start meets its hollow), as in
    :data:`NOMINAL_PLANAR`; None where the draw is not a valid :class:`PlanarScenario`.

    Draws, in this order: start_q uniform at least 0.3 rad inside the joint limits; the goal 0.8-1.3 m
    (uniform) from the start's end effector in a uniform direction (the nominal: 1.19 m); the
    arc's middle post at a fraction uniform in [0.35, 0.65] of the way from that end effector to
    the goal, the arc's radius uniform in [0.2, 0.4] m and the surface gap between neighbouring
    posts uniform in [0, 2] cm. None also where the straight way from the end effector to the
    goal crosses the negative x axis: joint 1 stops at +-pi, so the arm would have to turn the
    long way round (a trap of the joint limit, not of the posts).
    """
    (lo1, hi1), (lo2, hi2) = Q_LIMITS
    q = (rng.uniform(lo1 + 0.3, hi1 - 0.3), rng.uniform(lo2 + 0.3, hi2 - 0.3))
    tip = _elbow_and_tip(q)[1]
    length, direction = rng.uniform(0.8, 1.3), rng.uniform(-math.pi, math.pi)
    way = length * np.array([math.cos(direction), math.sin(direction)])
    goal = tip + way
    fraction, arc, gap = rng.uniform(0.35, 0.65), rng.uniform(0.2, 0.4), rng.uniform(0.0, 0.02)
    if tip[1] * goal[1] <= 0.0 and way[1] != 0.0 and tip[0] - tip[1] * way[0] / way[1] < 0.0:
        return None  # the way crosses y = 0 at x < 0
    d = way / length
    n = np.array([-d[1], d[0]])
    centre = tip + fraction * way - arc * d  # the hollow faces the start: the outer posts lean back
    spread = 2.0 * math.asin((2.0 * POST_RADIUS + gap) / (2.0 * arc))
    posts = [centre + arc * (math.cos(phi) * d + math.sin(phi) * n) for phi in (-spread, 0.0, spread)]
    try:
        return PlanarScenario(start_q=q, goal=tuple(goal), obstacles=tuple((*p, POST_RADIUS) for p in posts))
    except ValueError:
        return None


BANK_ASSET = "planar_random_bank.json"
"""The shipped bank of :func:`bank_scenarios` (an asset, written by scripts/build_planar_bank.py)."""
BANK_SPLITS = ("train", "heldout")


def bank_scenarios(split: str) -> tuple[PlanarScenario, ...]:
    """The ``split`` (``"train"`` or ``"heldout"``) part of the shipped bank: drawn scenarios
    in which FIRAS steepest descent was verified trapped. ValueError naming the file if it is
    not a valid bank."""
    if not isinstance(split, str) or split not in BANK_SPLITS:
        raise ValueError(f"bank must be one of {BANK_SPLITS}, got {split!r}")
    return _read_bank(split)


@functools.cache
def _read_bank(split: str) -> tuple[PlanarScenario, ...]:
    path = asset_path(BANK_ASSET)
    try:
        entries = json.loads(path.read_text())[split]
        scenarios = tuple(PlanarScenario(start_q=tuple(e["start_q"]), goal=tuple(e["goal"]),
                                         obstacles=tuple(tuple(o) for o in e["obstacles"])) for e in entries)
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: not a valid scenario bank ({type(error).__name__}: {error})") from None
    if not scenarios or any(len(s.obstacles) != 3 or {o[2] for o in s.obstacles} != {POST_RADIUS} for s in scenarios):
        raise ValueError(f"{path}: the {split!r} part must hold scenarios of three posts of radius {POST_RADIUS}")
    return scenarios
