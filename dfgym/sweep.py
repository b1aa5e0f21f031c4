"""Parameter sweeps: one env, one policy, a grid or a seeded random sample of env keyword
arguments and policy parameters, each point run over the same seeds by the evaluation's
executor (local processes or Ray), summarised per point and as a Pareto front.

A parameter is ``KEY=V1,V2,...`` (Python literals; a grid axis, or a set to draw from) or,
with ``sample``, ``KEY=LOW:HIGH`` (uniform) or ``KEY=LOW:HIGH:log`` (log-uniform). A key the
env takes (``eps`` and its cell's and task's keywords) goes to the env, any other to the
policy (``alpha``, ``beta``, ``k_d``, ...): :func:`route` builds both once per point, so a bad
key or value fails before any episode.
"""

from __future__ import annotations

import ast
import csv
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from dfgym.evaluation import EpisodeResult, EpisodeTask, aggregate
from dfgym.metrics import METRIC_NAMES, Interval, mean_interval
from dfgym.report import COLUMNS, _csv_value, table_cells

HIGHER_IS_SAFER = ("min_distance",)
"""Safety metrics where more is safer; every other one offered for the front is a cost."""
MIN_INTERVAL_SEEDS = 3
"""Fewer values than this draw no interval on the front's plot (with two, Student's t makes it
12.7 standard errors wide)."""
SAFETY_METRICS = ("min_distance", "peak_danger_field", "danger_field_integral", "sdf_per_metre", "peak_ddf",
                  "near_speed", "collision_steps", "peak_contact_force", "peak_force_human")
"""Metrics :func:`pareto_front` may trade against the time to goal."""


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its values, or (with a sample) a range ``low:high`` (``log``)."""

    key: str
    values: tuple = ()
    low: float | None = None
    high: float | None = None
    log: bool = False


def parse_axis(text: str) -> Axis:
    """``KEY=V1,V2,...`` or ``KEY=LOW:HIGH[:log]``; ValueError naming the argument."""
    key, sep, body = text.partition("=")
    if not sep or not key.isidentifier() or not body:
        raise ValueError(f"--param: expected KEY=V1,V2,... or KEY=LOW:HIGH[:log], got {text!r}")
    parts = body.split(":")
    if len(parts) in (2, 3) and "," not in body:
        if len(parts) == 3 and parts[2] != "log":
            raise ValueError(f"--param {key}: a range is LOW:HIGH or LOW:HIGH:log, got {body!r}")
        try:
            low, high = float(parts[0]), float(parts[1])
        except ValueError:
            raise ValueError(f"--param {key}: range bounds must be numbers, got {body!r}") from None
        log = len(parts) == 3
        if not (math.isfinite(low) and math.isfinite(high) and low < high) or (log and low <= 0.0):
            raise ValueError(f"--param {key}: a range needs finite LOW < HIGH (LOW > 0 for log), got {body!r}")
        return Axis(key, low=low, high=high, log=log)
    try:  # Python literals, commas inside brackets included: k_d=[5,5],[10,10]
        values = list(ast.literal_eval(f"[{body}]"))
    except (ValueError, SyntaxError):  # else each item a literal or a string: human_script=a,b
        values = [literal_or_text(item) for item in body.split(",")]
    if any(values[i] == values[j] for i in range(len(values)) for j in range(i)):
        raise ValueError(f"--param {key}: a value is given twice in {body!r}")
    return Axis(key, values=tuple(values))


def literal_or_text(text: str):
    """``text`` as a Python literal if it parses as one, else the string itself."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def points(axes: Sequence[Axis], sample: int | None = None, seed: int = 0) -> list[dict[str, object]]:
    """The grid of ``axes`` (every combination, the first axis slowest), or ``sample`` points
    drawn from ``np.random.default_rng(seed)``: each axis uniformly from its values or range;
    if every axis is a list of values, ``sample`` distinct points of the grid (no point twice)."""
    keys = [a.key for a in axes]
    if len(set(keys)) < len(keys):
        raise ValueError(f"--param: a key is given twice ({', '.join(keys)})")
    ranged = [a.key for a in axes if not a.values]
    grid = [] if ranged else [dict(zip(keys, c)) for c in itertools.product(*(a.values for a in axes))]
    if sample is None:
        if ranged:
            raise ValueError(f"--param {ranged[0]}: a range LOW:HIGH needs --sample N (a grid needs values)")
        return grid
    if sample < 1:
        raise ValueError(f"--sample must be >= 1, got {sample}")
    rng = np.random.default_rng(seed)
    if grid:
        if sample > len(grid):
            raise ValueError(f"--sample {sample}: the grid of the --param values has only {len(grid)} points "
                             "(run the grid itself, without --sample)")
        return [grid[i] for i in rng.choice(len(grid), size=sample, replace=False)]
    drawn = []
    for _ in range(sample):
        point = {}
        for a in axes:
            if a.values:
                point[a.key] = a.values[int(rng.integers(len(a.values)))]
            elif a.log:
                point[a.key] = float(math.exp(rng.uniform(math.log(a.low), math.log(a.high))))
            else:
                point[a.key] = float(rng.uniform(a.low, a.high))
        drawn.append(point)
    return drawn


NOT_SWEPT = {
    "render_mode": "the evaluation renders itself (dfgym eval --video)",
    "control_dt": "the policy holds its command for the env's control period",
    "control_mode": "the env's robot says how it is driven",
    "action_scale": "give it to the env, whose action it scales (and the policy reads it there)",
    "danger_field_params": "give eps to the env (the policy reads the env's danger field)",
    "robot_model": "the env's robot",
}
"""Keys a sweep refuses, and why."""


def env_keys(env_id: str, point: dict[str, object]) -> set[str]:
    """The keys of ``point`` the env takes (the others go to the policy), found by making the
    env with each; ValueError naming a key the env refuses for another reason than not taking
    it, or a key of :data:`NOT_SWEPT`."""
    import gymnasium as gym

    from dfgym.tasks import UnknownEnvParameter

    taken = set()
    for key, value in point.items():
        if key in NOT_SWEPT:
            raise ValueError(f"--param {key}: not a sweep parameter ({NOT_SWEPT[key]})")
        try:
            gym.make(env_id, **{key: value}).close()
        except UnknownEnvParameter as error:
            if key not in getattr(error.__cause__, "names", error.names):
                raise ValueError(f"--param {key}={value!r} on {env_id}: {error}") from None
        except (TypeError, ValueError) as error:
            raise ValueError(f"--param {key}={value!r} on {env_id}: {error}") from None
        else:
            taken.add(key)
    return taken


def route(env_id: str, spec, point: dict[str, object], env_side: set[str]) -> tuple[tuple, tuple]:
    """(env kwargs, policy params) of ``point``, each sorted (key, value) pairs, the keys in
    ``env_side`` (:func:`env_keys`) to the env. Builds the env and the policy once, so that a bad
    value raises ValueError naming it here."""
    import gymnasium as gym

    from dfgym.policy_specs import RANDOM, make_agent

    env_kwargs = {k: v for k, v in point.items() if k in env_side}
    policy_params = {k: v for k, v in point.items() if k not in env_side}
    if policy_params and (spec.path is not None or spec.name == RANDOM):
        raise ValueError(f"--param {', '.join(policy_params)}: not a keyword of {env_id}, and {spec.name} takes no "
                         "parameters (only the built-in controllers do)")
    described = ", ".join(f"{k}={v!r}" for k, v in point.items())
    try:
        env = gym.make(env_id, **env_kwargs)
    except (TypeError, ValueError) as error:
        raise ValueError(f"--param {described} on {env_id}: {error}") from None
    try:
        make_agent(replace(spec, params=tuple(sorted(policy_params.items()))), env, 0)
    except (TypeError, ValueError) as error:
        raise ValueError(f"--param {described} for {spec.name} on {env_id}: {error}") from None
    finally:
        env.close()
    return tuple(sorted(env_kwargs.items())), tuple(sorted(policy_params.items()))


def tasks(env_id: str, spec, routed: Sequence[tuple[tuple, tuple]], seeds: Sequence[int],
          max_steps: int | None) -> list[EpisodeTask]:
    """The episodes of a sweep: every point (env kwargs, policy params) over every seed, point by point."""
    return [EpisodeTask(env_id, replace(spec, params=params), seed, max_steps, None, env_kwargs)
            for env_kwargs, params in routed for seed in seeds]


SWEEP_TIME = "time_to_goal_or_end"
"""The front's time: the time to goal, a seed that never reached it counted at its episode's
end (the time limit or --max-steps), so that a point cannot win by failing its slow seeds."""


def _time_or_end(result: EpisodeResult) -> float:
    reached = result.metrics["time_to_goal"]
    return reached if math.isfinite(reached) else float(result.series["time"][-1])


def summarise(results: Sequence[EpisodeResult], n_points: int) -> list[dict[str, Interval]]:
    """Per point (results in :func:`tasks` order), the mean and 95% interval of every metric
    and of :data:`SWEEP_TIME`."""
    per_point = len(results) // n_points
    chunks = [results[i * per_point:(i + 1) * per_point] for i in range(n_points)]
    return [{**next(iter(aggregate(chunk).values())), SWEEP_TIME: mean_interval([_time_or_end(r) for r in chunk])}
            for chunk in chunks]


def label(point: dict[str, object]) -> str:
    """``key=value ...`` of a point for tables and plots, floats to 4 significant digits
    (``sweep.csv`` keeps them exactly)."""
    return " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in point.items())


def pareto_front(times: Sequence[float], safety: Sequence[float], higher_is_safer: bool) -> list[bool]:
    """Whether each point is non-dominated in (time, safety): no other point is as fast and as
    safe and strictly better in one. Points without a finite time or safety are not on it."""
    sign = -1.0 if higher_is_safer else 1.0
    cost = [(t, sign * s) for t, s in zip(times, safety)]
    finite = [math.isfinite(t) and math.isfinite(s) for t, s in cost]
    return [finite[i] and not any(finite[j] and cost[j][0] <= cost[i][0] and cost[j][1] <= cost[i][1]
                                  and cost[j] != cost[i] for j in range(len(cost)))
            for i in range(len(cost))]


def write_sweep(out: Path, point_values: Sequence[dict[str, object]], results: Sequence[EpisodeResult],
                summary: Sequence[dict[str, Interval]], safety: str, front: Sequence[bool]) -> list[Path]:
    """``out/episodes.csv`` (one row per episode: point, parameters, seed, metrics),
    ``out/sweep.csv`` (one row per point: its parameters, then each metric's n, mean and 95%
    half-width, and whether it is on the front, :func:`front_of`) and ``out/pareto.png`` (time
    to goal against ``safety``, the front marked)."""
    keys = list(point_values[0])
    episodes = out / "episodes.csv"
    per_point = len(results) // len(point_values)
    with episodes.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["point", *keys, "seed", *METRIC_NAMES])
        for index, r in enumerate(results):
            values = point_values[index // per_point]
            w.writerow([index // per_point, *(repr(values[k]) for k in keys), r.seed,
                        *(_csv_value(r.metrics[m]) for m in METRIC_NAMES)])
    path = out / "sweep.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        columns = (*METRIC_NAMES, SWEEP_TIME)
        w.writerow(["point", *keys, *(f"{m}_{x}" for m in columns for x in ("n", "mean", "ci95_half_width")), "pareto"])
        for i, (values, s) in enumerate(zip(point_values, summary)):
            w.writerow([i, *(repr(values[k]) for k in keys),
                        *(x for m in columns for x in (s[m].n, repr(s[m].mean), repr(s[m].half_width))),
                        int(front[i])])
    return [episodes, path, plot_pareto(out / "pareto.png", point_values, summary, safety, front)]


def write_html(path: Path, rows: dict[str, dict[str, Interval]], safety: str, command: str, pareto: Path,
               notes: Sequence[str] = ()) -> Path:
    """report.html: the points' table (row labels as the terminal's, 95% intervals), the legend and pareto.png."""
    from dfgym.html_report import Section, write_report

    header, body, columns = table_cells(rows, interval=True)
    legend = [("*", f"on the Pareto front of time to goal against {safety}"), *((COLUMNS[m][0], COLUMNS[m][2]) for m in columns)]
    return write_report(path, "dfgym sweep", command, [Section("points", header, body, legend, [pareto])], notes)


def front_of(summary: Sequence[dict[str, Interval]], safety: str) -> list[bool]:
    """:func:`pareto_front` of the points' mean :data:`SWEEP_TIME` and mean ``safety``."""
    return pareto_front([s[SWEEP_TIME].mean for s in summary], [s[safety].mean for s in summary],
                        safety in HIGHER_IS_SAFER)


def plot_pareto(path: Path, point_values, summary, safety: str, front: Sequence[bool]) -> Path:
    """:data:`SWEEP_TIME` (x) against ``safety`` (y), one marker per point labelled with its
    number, 95% intervals from :data:`MIN_INTERVAL_SEEDS` values, the non-dominated points joined."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, legend_ax) = plt.subplots(1, 2, figsize=(10, 5), width_ratios=(3, 1), layout="constrained")
    placed, missing = [], []
    for i, s in enumerate(summary):
        t, y = s[SWEEP_TIME], s[safety]
        if not (math.isfinite(t.mean) and math.isfinite(y.mean)):
            missing.append(i)
            continue
        placed.append((t.mean, y.mean, i))
        shown = t.n >= MIN_INTERVAL_SEEDS and y.n >= MIN_INTERVAL_SEEDS
        ax.errorbar(t.mean, y.mean, xerr=t.half_width if shown else None, yerr=y.half_width if shown else None,
                    fmt="o", color="tab:red" if front[i] else "tab:gray", capsize=3)
        ax.annotate(str(i), (t.mean, y.mean), textcoords="offset points", xytext=(5, 5), fontsize=8)
    on_front = sorted((t, y) for t, y, i in placed if front[i])
    if on_front:
        ax.plot(*zip(*on_front), color="tab:red", lw=1, label="non-dominated")
        ax.legend(fontsize=8)
    ax.set_xlabel("time to goal (s), a seed that failed counted at its episode's end")
    ax.set_ylabel(f"{COLUMNS[safety][0]} ({'higher' if safety in HIGHER_IS_SAFER else 'lower'} is safer)")
    n = min((s[safety].n for s in summary), default=0)
    ax.set_title(f"{n} seed(s) per point; 95% intervals where a point has {MIN_INTERVAL_SEEDS} or more values",
                 fontsize=9)
    if placed:  # the means set the view; wide intervals of few seeds run off it
        for axis, values in ((ax.set_xlim, [t for t, _, _ in placed]), (ax.set_ylim, [y for _, y, _ in placed])):
            low, high = min(values), max(values)
            margin = 0.15 * (high - low) or 0.15 * abs(high) or 1.0
            axis(low - margin, high + margin)
    lines = [f"{i}: {label(point_values[i])}  success {s['success'].mean:.2f}" for i, s in enumerate(summary)]
    if missing:
        lines.append("not placed (no finite value): " + ", ".join(map(str, missing)))
    legend_ax.axis("off")
    legend_ax.text(0.0, 1.0, "\n".join(lines), fontsize=7, va="top", family="monospace")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
