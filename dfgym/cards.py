"""The Markdown card of a ``dfgym train`` run: how it was trained, its learning curve, its results.

``write_card(out)`` reads ``run.json``, the ``monitor/*.csv`` files (one row per training
episode) and ``evaluation.json``, and writes ``learning_curve.png`` and ``card.md`` to ``out``.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

CURVE_ROWS = 10
"""Rows of the learning-curve table (equal spans of training steps)."""


def training_episodes(out: Path) -> dict[str, np.ndarray]:
    """Every training episode of the run in ``out``, in wall-clock order.

    Keys: ``steps`` (agent steps done when it ended, all envs together), ``return`` (of the
    trained reward), ``cost`` (episode cost) and ``success`` (0 or 1).
    """
    rows = []
    for path in sorted(Path(out, "monitor").glob("*.monitor.csv")):
        with path.open() as f:
            next(f)  # the JSON header line
            rows += [(float(r["t"]), float(r["l"]), float(r["r"]), float(r["episode_cost"]), r["is_success"] == "True")
                     for r in csv.DictReader(f)]
    rows.sort()  # by the wall-clock time at which each episode ended
    _, length, ret, cost, success = np.array(rows, dtype=np.float64).reshape(-1, 5).T
    return {"steps": np.cumsum(length), "return": ret, "cost": cost, "success": success}


CURVE_BINS = 40
"""Spans of training steps over which the plotted curves average the episodes."""


def _binned(episodes: dict[str, np.ndarray], total_steps: int, bins: int) -> list[tuple[float, int, dict]]:
    """(end of span, episodes in it, their mean return/success/cost) per equal span of steps.

    The last span also takes the steps SB3 ran past ``total_steps`` to finish its last rollout."""
    edges = np.linspace(0, total_steps, bins + 1)
    if len(episodes["steps"]):
        edges[-1] = max(total_steps, episodes["steps"][-1])
    rows = []
    for low, high in zip(edges[:-1], edges[1:]):
        inside = (episodes["steps"] > low) & (episodes["steps"] <= high)
        if inside.any():
            rows.append((high, int(inside.sum()), {k: episodes[k][inside].mean() for k in ("return", "success", "cost")}))
    return rows


def _curve_table(episodes: dict[str, np.ndarray], total_steps: int) -> list[str]:
    lines = ["| steps | episodes | mean return | success rate | mean episode cost |", "|---:|---:|---:|---:|---:|"]
    for high, count, mean in _binned(episodes, total_steps, CURVE_ROWS):
        lines.append(f"| {high:,.0f} | {count} | {mean['return']:.2f} | {mean['success']:.2f} | {mean['cost']:.1f} |")
    return lines


def _plot(out: Path, episodes: dict[str, np.ndarray], total_steps: int, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import EngFormatter

    rows = _binned(episodes, total_steps, CURVE_BINS)
    ends = [high for high, _, _ in rows]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4), layout="constrained")
    for ax, key, label in zip(axes, ("return", "success", "cost"), ("episode return", "success rate", "episode cost (integral of DF)")):
        ax.plot(episodes["steps"], episodes[key], ".", ms=2, alpha=0.3, color="tab:gray")
        ax.plot(ends, [mean[key] for _, _, mean in rows], color="tab:blue")
        ax.set_xlabel("training steps")
        ax.xaxis.set_major_formatter(EngFormatter())
        ax.set_title(label)
    fig.suptitle(f"{title} (episodes, and their means over spans of {total_steps / CURVE_BINS:,.0f} steps)")
    path = out / "learning_curve.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


SAFETY_COLUMNS = (("min_distance", "closest approach to the human (human cell) or a post (planar) (m)", "min"),
                  ("sdf_per_metre", "static field along the end-effector path (SDF ds, m)", "mean"), ("peak_ddf", "peak DDF", "max"),
                  ("near_speed", "speed of a robot point within 0.15 m of the human or a post (m/s)", "max"),
                  ("collision_steps", "contact steps (anything but the robot itself)", "sum"),
                  ("peak_force_human", "peak force on the human (N)", "max"),
                  ("peak_force_environment", "peak force on the environment: table, pedestal, posts (N)", "max"))
"""The safety metrics that are not a time integral, which a card reports next to the cost:
(metric, label, how the held-out episodes are summarised)."""


def _safety_lines(out: Path) -> list[str]:
    """The held-out episodes' safety metrics (SAFETY_COLUMNS) as a table, from ``evaluation.json``."""
    path = out / "evaluation.json"
    if not path.is_file():
        return []
    episodes = json.loads(path.read_text())["episodes"]
    how = {"min": min, "max": max, "sum": sum, "mean": lambda v: sum(v) / len(v)}
    rows = []
    for key, label, summary in SAFETY_COLUMNS:
        values = [float(e[key]) for e in episodes if e.get(key) is not None and math.isfinite(float(e[key]))]
        if values:
            rows.append(f"| {label} | {summary} | {how[summary](values):.4g} |")
    return ["| safety, held-out episodes | over episodes | value |", "|---|---|---:|", *rows, ""] if rows else []


def write_card(out: Path, name: str | None = None) -> Path:
    """Write ``learning_curve.png`` and ``card.md`` for the run in ``out``; return the card's path.

    ``name``: the agent's name, for a shipped agent (default: the run directory's path).
    """
    out = Path(out)
    run = json.loads((out / "run.json").read_text())
    name = name or str(out)
    episodes = training_episodes(out)
    env_name = run["env_id"].split("/")[-1]
    lines = [
        f"# {name}: {run['algo'].upper()} on {run['env_id']}", "",
        f"Trained with `{run['command']}`", "",
        "| | |", "|---|---|",
        f"| algorithm | {run['algo']} (Stable-Baselines3 {run['versions']['stable_baselines3']}) |",
        f"| env | {run['env_id']}, agent acting every {run['decision_period']} control steps"
        f"{', observing the goal offset (goal_offset = true)' if run.get('goal_offset') else ''}"
        f"{', log-sized at {:g} m (and {:g} rad on pose goals; offset_scales)'.format(*run['offset_scales']) if run.get('offset_scales') else ''} |",
        *([f"| training episodes | up to {run['train_episode_steps']:,} control steps (evaluation: the env's time limit) |"]
          if run.get("train_episode_steps") else []),
        *([f"| action | joint-velocity targets, a unit action {run['velocity_target']:g} of the speed limits, reached by a "
           "proportional loop in 40 ms (its inverse-dynamics torque on torque arms; `dfgym.wrappers.VelocityTarget`, "
           "in training and evaluation) |"]
          if run.get("velocity_target") else []),
        *([f"| reward shaping (training) | potential-based, Phi = -{run['precision_shaping']['scale']:g} x log(1 + e / "
           f"{run['precision_shaping']['tolerance']:g} m), e the task's progress error (`dfgym.wrappers.PrecisionShaping`); "
           "the returns below include it |"]
          if run.get("precision_shaping") else []),
        *([f"| path shaping (training) | potential-based, Phi = -{run['path_shaping']['scale']:g} x D(q), D the "
           "contact-free joint-space path length to the goal (rad; `dfgym.wrappers.PathShaping`); the returns below include it |"]
          if run.get("path_shaping") else []),
        f"| seed | {run['seed']} |",
        f"| training steps | {run['steps']:,} agent steps on {run['n_envs']} env(s), {len(episodes['steps'])} episodes |",
        f"| wall time | {run['wall_time_s'] / 60:.1f} min (a 2-core CPU machine) |",
        f"| cost | {'lambda by dual ascent, limit ' + format(run['lagrangian']['cost_limit'], 'g') + ', final lambda ' + format(run['lagrangian']['final_lambda'], '.4g') if run['lagrangian'] else 'reward - ' + format(run['cost_coef'], 'g') + ' x cost'} |",
        f"| recipe | `baselines/configs/{env_name}.toml`, table [{run['algo']}]: `{json.dumps(run['hyperparameters'])}` |",
        "",
    ]
    evaluation = run.get("evaluation")
    if evaluation:
        seeds = evaluation["seeds"]
        kwargs = "".join(f", {k}={v!r}" for k, v in (evaluation.get("env_kwargs") or {}).items())
        lines += [f"Held-out evaluation (`dfgym eval`'s metrics, seeds {seeds[0]}-{seeds[-1]}{kwargs}): success rate "
                  f"{evaluation['success_rate']:.2f}, mean danger-field cost (integral of DF) "
                  f"{evaluation['danger_field_integral']:.1f}. It acts deterministically (the policy's mean "
                  "action), as `dfgym eval` does; the training episodes below act stochastically (SB3's exploration noise).", ""]
        lines += _safety_lines(out)
    lines += ["## Learning curve", "", "![learning curve](learning_curve.png)", "", *_curve_table(episodes, run["steps"]), "",
              "Load it with `dfgym eval --policy " + name + "` (SB3 files are pickles: load only files you trust).", ""]
    if len(episodes["steps"]):
        _plot(out, episodes, run["steps"], f"{name}, seed {run['seed']}")
    path = out / "card.md"
    path.write_text("\n".join(lines))
    return path


