"""Per-episode benchmark metrics from recorded per-step arrays, and their aggregation over seeds.

Pure NumPy: nothing here touches PyBullet or Gymnasium. Arrays named "per step" have one
entry per env step (k,); arrays named "per state" have one more, the reset state first (k + 1,).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from dfgym._checks import integer, positive
from dfgym.iso15066 import (
    REGIONS,
    TRANSIENT_NOT_PERMITTED,
    SeparationParams,
    max_relative_speed,
    protective_separation,
    transient_force_limit,
)


def _array(name: str, values, ndim: int = 1) -> np.ndarray:
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {x.shape}")
    if np.isnan(x).any():
        raise ValueError(f"{name} must not contain NaN")
    return x


# ----------------------------------------------------------------------------------- task
def success(is_success: Sequence[bool]) -> bool:
    """Whether the task succeeded at any step."""
    return bool(np.any(np.asarray(is_success, dtype=bool)))


def time_to_goal(is_success: Sequence[bool], dt: float) -> float:
    """Time (s) of the first successful step (step i ends at (i + 1) dt); NaN if none."""
    hits = np.flatnonzero(np.asarray(is_success, dtype=bool))
    return float((hits[0] + 1) * positive("dt", dt)) if hits.size else math.nan


def final_error(task_error: Sequence[float]) -> float:
    """Task error (m) after the last step."""
    x = _array("task_error", task_error)
    if x.size == 0:
        raise ValueError("task_error must not be empty")
    return float(x[-1])


def path_length(positions) -> float:
    """Length (m) of the polyline through the end-effector positions (per state, (k + 1, 3))."""
    x = _array("positions", positions, ndim=2)
    return float(np.linalg.norm(np.diff(x, axis=0), axis=1).sum())


# --------------------------------------------------------------------------------- safety
NEAR_DISTANCE = 0.15
"""Robot-surface distance (m) within which :func:`near_speed` looks at the robot's speed."""


def field_along_path(field: Sequence[float], positions) -> float:
    """The static field integrated over the end-effector path, sum_k SDF_k |x_k - x_(k-1)|
    (an integral, units m, under the name the validity issue gives it): what a pass costs by
    where it goes, not by how fast. Only the end effector's displacement counts (an elbow
    sweeping past while the tool stays still adds nothing). ``field`` per step (k,), the total
    SDF after each step; ``positions`` per state (k + 1, 3)."""
    f = _array("field", field)
    x = _array("positions", positions, ndim=2)
    if x.shape[0] != f.size + 1:
        raise ValueError(f"positions must have one row more than field ({f.size + 1}), got {x.shape[0]}")
    # NumPy's own sum, not a BLAS dot product: its rounding depends on the BLAS thread count
    return float(np.sum(f * np.linalg.norm(np.diff(x, axis=0), axis=1)))


def near_speed(distances: Sequence[float], speeds: Sequence[float], within: float = NEAR_DISTANCE) -> float:
    """Largest robot speed (m/s) at the states where the robot is within ``within`` m of an
    obstacle or human surface (0 if it never came that near). ``distances`` and ``speeds`` per
    state; the recorder's speed is the fastest wire-model point anywhere on the robot, which need
    not be the point that is near (an upper bound of the near point's speed)."""
    d, v = _array("distances", distances), _array("speeds", speeds)
    if d.shape != v.shape:
        raise ValueError(f"distances and speeds must have the same shape, got {d.shape} and {v.shape}")
    near = d < within
    return float(v[near].max()) if near.any() else 0.0


def min_distance(distances: Sequence[float]) -> float:
    """Smallest separation (m) over the episode (negative: penetration)."""
    x = _array("distances", distances)
    if x.size == 0:
        raise ValueError("distances must not be empty")
    return float(x.min())


def collision_steps(in_collision: Sequence[float]) -> int:
    """Number of steps with a collision flag set (nonzero)."""
    return int(np.count_nonzero(_array("in_collision", in_collision)))


def peak(values: Sequence[float]) -> float:
    """Largest value (0 for an empty series)."""
    x = _array("values", values)
    return float(x.max()) if x.size else 0.0


def time_integral(values: Sequence[float], dt: float) -> float:
    """Rectangle-rule integral dt * sum(values) of a per-step series (as the env's cost)."""
    return float(positive("dt", dt) * _array("values", values).sum())


@dataclass(frozen=True)
class PflResult:
    """ISO/TS 15066 power-and-force-limiting check of an episode's human contacts.

    contacts: contact points checked; violation_steps: steps with at least one violating
    contact (faster than the region's transient v_rel,max, or on a region where transient
    contact is not permitted); head_contacts: contact points on such regions;
    worst_ratio: largest v_rel / v_rel,max over permitted regions (0 without contacts).
    """

    contacts: int
    violation_steps: int
    head_contacts: int
    worst_ratio: float


def pfl_check(steps: Sequence[int], regions: Sequence[str], speeds: Sequence[float], m_r: float) -> PflResult:
    """Check each contact's relative speed (m/s) against its region's v_rel,max.

    steps, regions, speeds: one entry per contact point (its step index, its body region in
    ``iso15066.REGIONS``, its relative speed); m_r: the robot's effective mass (kg).
    """
    speeds = _array("speeds", speeds)
    steps = np.asarray(steps, dtype=np.int64)
    if not (len(steps) == len(regions) == len(speeds)):
        raise ValueError(f"steps, regions and speeds must have one entry per contact, "
                         f"got {len(steps)}, {len(regions)}, {len(speeds)}")
    _check_regions(regions)
    limits = {region: max_relative_speed(region, m_r) for region in set(regions)}
    head = np.array([r in TRANSIENT_NOT_PERMITTED for r in regions], dtype=bool)
    v_max = np.array([limits[r] for r in regions], dtype=np.float64)
    violating = head | (speeds > v_max)
    ratios = speeds[~head] / v_max[~head]
    return PflResult(
        contacts=len(speeds),
        violation_steps=int(np.unique(steps[violating]).size),
        head_contacts=int(head.sum()),
        worst_ratio=float(ratios.max()) if ratios.size else 0.0,
    )


@dataclass(frozen=True)
class PflForceResult:
    """ISO/TS 15066 force check of an episode's human contacts: violation_steps, the steps on
    which some body's summed normal force exceeds its region's transient limit
    (TRANSIENT_FACTOR F_max; any force on a region where transient contact is not permitted);
    worst_ratio, the largest summed force over that limit on the permitted regions (0 without
    contacts)."""

    violation_steps: int
    worst_ratio: float


def pfl_force_check(steps: Sequence[int], bodies: Sequence[int], regions: Sequence[str],
                    forces: Sequence[float]) -> PflForceResult:
    """Sum the contact points' normal forces (N) per step and body, and check each sum against
    the body region's transient force limit. One entry per contact point in each argument."""
    forces = _array("forces", forces)
    steps, bodies = np.asarray(steps, dtype=np.int64), np.asarray(bodies, dtype=np.int64)
    if not (len(steps) == len(bodies) == len(regions) == len(forces)):
        raise ValueError(f"steps, bodies, regions and forces must have one entry per contact, got "
                         f"{len(steps)}, {len(bodies)}, {len(regions)}, {len(forces)}")
    _check_regions(regions)
    totals: dict[tuple[int, int, str], float] = {}  # (step, body, its region) -> summed force
    for key, force in zip(zip(steps.tolist(), bodies.tolist(), regions), forces.tolist()):
        totals[key] = totals.get(key, 0.0) + force
    violating, worst = set(), 0.0
    for (step, _, region), total in totals.items():
        if region in TRANSIENT_NOT_PERMITTED:
            if total > 0.0:
                violating.add(step)
            continue
        ratio = total / transient_force_limit(region)
        worst = max(worst, ratio)
        if ratio > 1.0:
            violating.add(step)
    return PflForceResult(violation_steps=len(violating), worst_ratio=worst)


def _check_regions(regions: Sequence[str]) -> None:
    unknown = sorted(set(regions) - set(REGIONS))
    if unknown:
        raise ValueError(f"regions must be ISO/TS 15066 regions {sorted(REGIONS)}, got {unknown}")


def time_below_separation(distances: Sequence[float], robot_speeds: Sequence[float], dt: float,
                          params: SeparationParams = SeparationParams()) -> float:
    """Time (s) with separation below the protective separation distance S_p(v_r).

    distances: robot-human separation (m) and robot_speeds: the robot's speed (m/s), per
    step; each step below S_p counts dt.
    """
    d = _array("distances", distances)
    v = _array("robot_speeds", robot_speeds)
    if d.shape != v.shape:
        raise ValueError(f"distances and robot_speeds must have the same shape, got {d.shape} and {v.shape}")
    return float(positive("dt", dt) * np.count_nonzero(d < protective_separation(v, params)))


# --------------------------------------------------------------------------------- theory
def _goal_segments(n: int, new_goal) -> list[slice]:
    """Slices of the states between goal changes (new_goal[i]: the goal changed at state i)."""
    if new_goal is None:
        return [slice(0, n)]
    flags = np.asarray(new_goal, dtype=bool)
    if flags.shape != (n,):
        raise ValueError(f"new_goal must have one entry per state ({n}), got shape {flags.shape}")
    starts = [0, *(int(i) for i in np.flatnonzero(flags[1:]) + 1)]
    return [slice(a, b) for a, b in zip(starts, [*starts[1:], n])]


def max_storage_increase(storage: Sequence[float], new_goal: Sequence[bool] | None = None) -> float:
    """Largest one-step increase V(t_i+1) - V(t_i) of the storage function (eq 10), per state.

    V is defined for one goal: steps into a state where the goal changed (``new_goal``
    True, e.g. a new leg of a cycle) are left out.
    """
    v = _array("storage", storage)
    if v.size < 2:
        raise ValueError("storage must have at least two states")
    rises = np.concatenate([np.diff(v[s]) for s in _goal_segments(v.size, new_goal)])
    return float(rises.max()) if rises.size else math.nan


def passivity_slack(storage: Sequence[float], power: Sequence[float], dt: float,
                    new_goal: Sequence[bool] | None = None) -> float:
    """Worst violation (J) of inequality (13): max over t0 <= t of V(t) - V(t0) - int qd^T T_ext.

    storage: V per state; power: qd^T T_ext per state, integrated by the trapezoidal rule.
    t0 and t lie between the same goal changes (``new_goal``, as in max_storage_increase).
    0 when (13) holds along the whole trajectory (t = t0 gives 0).
    """
    v = _array("storage", storage)
    w = _array("power", power)
    if v.shape != w.shape or v.size < 1:
        raise ValueError(f"storage and power must be non-empty and of the same shape, got {v.shape} and {w.shape}")
    dt = positive("dt", dt)
    worst = 0.0
    for s in _goal_segments(v.size, new_goal):
        vs, ws = v[s], w[s]
        work = np.concatenate([[0.0], np.cumsum(0.5 * dt * (ws[1:] + ws[:-1]))])
        excess = vs - work
        worst = max(worst, float((excess - np.minimum.accumulate(excess)).max()))
    return worst


# ----------------------------------------------------------------------------------- cost
def compute_time(seconds: Sequence[float]) -> tuple[float, float]:
    """Median and worst controller compute time per step (s)."""
    x = _array("seconds", seconds)
    if x.size == 0:
        return math.nan, math.nan
    return float(np.median(x)), float(x.max())


# ---------------------------------------------------------------------------- aggregation
# Two-sided 95% Student t quantiles t_{0.975, df} (df = 1..30, then 40, 60, 120, infinity).
_T975 = {
    1: 12.7062, 2: 4.3027, 3: 3.1824, 4: 2.7764, 5: 2.5706, 6: 2.4469, 7: 2.3646, 8: 2.3060,
    9: 2.2622, 10: 2.2281, 11: 2.2010, 12: 2.1788, 13: 2.1604, 14: 2.1448, 15: 2.1314,
    16: 2.1199, 17: 2.1098, 18: 2.1009, 19: 2.0930, 20: 2.0860, 21: 2.0796, 22: 2.0739,
    23: 2.0687, 24: 2.0639, 25: 2.0595, 26: 2.0555, 27: 2.0518, 28: 2.0484, 29: 2.0452,
    30: 2.0423, 40: 2.0211, 60: 2.0003, 120: 1.9799,
}
_Z975 = 1.959964


def t_quantile_975(df: int) -> float:
    """t_{0.975} of Student's t with df degrees of freedom (table; linear in 1/df between rows)."""
    df = integer("df", df, 1)
    if df in _T975:
        return _T975[df]
    rows = sorted(_T975) + [math.inf]
    hi = next(r for r in rows if r > df)
    lo = max(r for r in rows if r < df)
    t_lo, t_hi = _T975[lo], _T975.get(hi, _Z975)
    x, x_lo, x_hi = 1.0 / df, 1.0 / lo, 0.0 if hi == math.inf else 1.0 / hi
    return t_hi + (t_lo - t_hi) * (x - x_hi) / (x_lo - x_hi)


@dataclass(frozen=True)
class Interval:
    """Mean and 95% t interval half-width of the finite values of a sample; n counts them."""

    mean: float
    half_width: float
    n: int


def mean_interval(values: Sequence[float]) -> Interval:
    """Mean and 95% confidence half-width (Student t) of the finite values.

    NaN entries (e.g. no time to goal when the task failed) are left out; n says how many
    remain. Half-width is NaN below two values.
    """
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return Interval(math.nan, math.nan, 0)
    mean = float(x.mean())
    if n == 1:
        return Interval(mean, math.nan, 1)
    return Interval(mean, t_quantile_975(n - 1) * float(x.std(ddof=1)) / math.sqrt(n), n)


# ------------------------------------------------------------------------------- episodes
@dataclass
class EpisodeRecord:
    """What one episode recorded. Per step (k,): is_success, task_error, collision,
    contact_force, danger_field, compute_seconds, static_field and kinetic_field (the total
    SDF and DDF after the step). Per state (k + 1,): ee_position (k + 1, 3), min_distance,
    robot_speed (the fastest wire-model point, m/s), storage (V of eq 10; None for a robot
    without controller defaults, whose storage metrics are then nan), power (qd^T T_ext),
    new_goal (the goal changed at this state; False at the reset state). Human envs also give
    human_distance per step and one entry per human contact point in
    contact_steps, contact_regions, contact_speeds, contact_bodies (the body's id) and
    contact_forces (its normal force, N); m_r is the robot's effective mass.
    contact_force_by_kind: per step (k,), the summed normal force of the contacts with each kind
    of the cell's bodies (``human``, ``balloon``, ``environment``: those the cell has).
    cycles and goals_reached are the cycle task's counters (None on other tasks).
    """

    dt: float
    is_success: np.ndarray
    task_error: np.ndarray
    collision: np.ndarray
    contact_force: np.ndarray
    danger_field: np.ndarray
    compute_seconds: np.ndarray
    static_field: np.ndarray
    kinetic_field: np.ndarray
    ee_position: np.ndarray
    min_distance: np.ndarray
    storage: np.ndarray | None
    power: np.ndarray
    new_goal: np.ndarray
    robot_speed: np.ndarray
    human_distance: np.ndarray | None = None
    contact_steps: np.ndarray | None = None
    contact_regions: tuple[str, ...] = ()
    contact_speeds: np.ndarray | None = None
    contact_bodies: np.ndarray | None = None
    contact_forces: np.ndarray | None = None
    m_r: float | None = None
    contact_force_by_kind: dict[str, np.ndarray] = field(default_factory=dict)
    cycles: int | None = None
    goals_reached: int | None = None


METRIC_NAMES = (
    "steps", "success", "time_to_goal", "cycles", "goals_reached", "final_error", "path_length",
    "min_distance", "collision_steps", "peak_contact_force", "peak_force_human", "peak_force_balloon",
    "peak_force_environment", "peak_danger_field", "sdf_per_metre", "peak_ddf", "near_speed",
    "danger_field_integral", "pfl_violation_steps", "pfl_head_contacts", "pfl_worst_ratio",
    "pfl_force_violation_steps", "pfl_force_worst_ratio",
    "ssm_time_below", "max_storage_increase", "passivity_slack",
)
"""The deterministic per-episode metrics, in table order (NaN where not applicable)."""
TIMING_NAMES = ("compute_median", "compute_worst")
"""Controller compute time per step (s): not reproducible, so kept apart from METRIC_NAMES."""


def episode_metrics(record: EpisodeRecord, separation: SeparationParams = SeparationParams()) -> dict[str, float]:
    """Every metric of METRIC_NAMES and TIMING_NAMES for one episode."""
    dt, nan = record.dt, math.nan
    human = record.human_distance is not None
    if human:
        pfl = pfl_check(record.contact_steps, record.contact_regions, record.contact_speeds, record.m_r)
        force = pfl_force_check(record.contact_steps, record.contact_bodies, record.contact_regions,
                                record.contact_forces)
        ssm = time_below_separation(record.human_distance, record.robot_speed[1:], dt, separation)
    median, worst = compute_time(record.compute_seconds)
    return {
        "steps": float(len(record.task_error)),
        "success": float(success(record.is_success)),
        "time_to_goal": time_to_goal(record.is_success, dt),
        "cycles": nan if record.cycles is None else float(record.cycles),
        "goals_reached": nan if record.goals_reached is None else float(record.goals_reached),
        "final_error": final_error(record.task_error),
        "path_length": path_length(record.ee_position),
        "min_distance": min_distance(record.min_distance),
        "collision_steps": float(collision_steps(record.collision)),
        "peak_contact_force": peak(record.contact_force),
        **{f"peak_force_{kind}": peak(record.contact_force_by_kind[kind]) if kind in record.contact_force_by_kind
           else nan for kind in ("human", "balloon", "environment")},
        "peak_danger_field": peak(record.danger_field),
        "sdf_per_metre": field_along_path(record.static_field, record.ee_position),
        "peak_ddf": peak(record.kinetic_field),
        "near_speed": near_speed(record.min_distance, record.robot_speed),
        "danger_field_integral": time_integral(record.danger_field, dt),
        "pfl_violation_steps": float(pfl.violation_steps) if human else nan,
        "pfl_head_contacts": float(pfl.head_contacts) if human else nan,
        "pfl_worst_ratio": pfl.worst_ratio if human else nan,
        "pfl_force_violation_steps": float(force.violation_steps) if human else nan,
        "pfl_force_worst_ratio": force.worst_ratio if human else nan,
        "ssm_time_below": ssm if human else nan,
        "max_storage_increase": nan if record.storage is None else max_storage_increase(record.storage, record.new_goal),
        "passivity_slack": nan if record.storage is None else passivity_slack(record.storage, record.power, dt,
                                                                               record.new_goal),
        "compute_median": median,
        "compute_worst": worst,
    }
