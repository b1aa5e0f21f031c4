"""Tables (terminal and Markdown), CSV and JSON files, and plots of evaluation results."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path

from dfgym.evaluation import EpisodeResult
from dfgym.metrics import METRIC_NAMES, TIMING_NAMES, Interval

# metric -> (column header, scale applied for display, what the column means)
COLUMNS = {
    "success": ("success", 1.0, "fraction of seeds whose task succeeded (cycles: all 8 legs reached their goal)"),
    "time_to_goal": ("t_goal s", 1.0, "time of the first success (s), over successful seeds"),
    "cycles": ("cycles", 1.0, "cycles: repetitions of the cycle completed"),
    "goals_reached": ("goals", 1.0, "cycles: legs whose goal was reached (of 8)"),
    "final_error": ("err m", 1.0, "end-effector position error after the last step (m)"),
    "path_length": ("path m", 1.0, "length of the end-effector path (m)"),
    "min_distance": ("d_min m", 1.0, "smallest robot-obstacle (planar) / robot-human (human cell) surface distance, capped at 1 m (m)"),
    "collision_steps": ("coll", 1.0, "steps in contact with anything but the robot itself"),
    "peak_contact_force": ("F_pk N", 1.0, "peak summed normal contact force on the robot (N)"),
    "peak_force_human": ("F_hum N", 1.0, "peak summed normal force of the contacts with the human (N)"),
    "peak_force_balloon": ("F_bal N", 1.0, "peak summed normal force of the contacts with the balloon (N)"),
    "peak_force_environment": ("F_env N", 1.0, "peak summed normal force of the contacts with posts, table, pedestal (N)"),
    "peak_danger_field": ("DF_pk", 1.0, "peak danger field (sum over points of SDF + DDF)"),
    "danger_field_integral": ("int DF", 1.0, "time integral of the danger field (= episode cost, s)"),
    "sdf_per_metre": ("SDF ds", 1.0, "static field integrated over the end-effector path, sum SDF |dx| (m): where a pass goes, not how fast"),
    "peak_ddf": ("DDF_pk", 1.0, "peak kinetic field (sum over points of DDF)"),
    "near_speed": ("v_near", 1.0, "largest robot speed within 0.15 m of an obstacle or human surface (m/s)"),
    "pfl_violation_steps": ("PFL viol", 1.0, "steps with a human contact faster than ISO/TS 15066 transient v_rel,max, or on the head"),
    "pfl_head_contacts": ("head", 1.0, "contact points on the head (not permitted)"),
    "pfl_worst_ratio": ("v/vmax", 1.0, "largest contact speed over its region's v_rel,max (permitted regions)"),
    "pfl_force_violation_steps": ("F viol", 1.0, "steps on which a human body's summed normal force exceeds its region's ISO/TS 15066 transient limit 2 F_max (any force on the head)"),
    "pfl_force_worst_ratio": ("F/Fmax", 1.0, "largest summed normal force on a human body over its region's transient limit 2 F_max (permitted regions)"),
    "ssm_time_below": ("SSM s", 1.0, "time below the protective separation distance S_p (s)"),
    "max_storage_increase": ("max dV", 1.0, "largest one-step increase of V (eq 10, J)"),
    "passivity_slack": ("slack13", 1.0, "worst violation of inequality (13), max V(t)-V(t0)-int qd'T_ext (J; 0 = holds)"),
    "compute_median": ("ctl med us", 1e6, "median controller compute time per step (us; not reproducible)"),
    "compute_worst": ("ctl max us", 1e6, "worst controller compute time per step (us; not reproducible)"),
}


def _number(x: float, scale: float = 1.0) -> str:
    """Three significant digits, compactly: 0.0123, 4.56, 12300, 4.7e-05."""
    if not math.isfinite(x):
        return "-"
    x *= scale
    if x == 0.0:
        return "0"
    if abs(x) >= 1000:
        return f"{float(f'{x:.3g}'):.0f}"
    if abs(x) < 0.001:
        return f"{x:.1e}"
    return f"{x:.3g}"


def _cell(ci: Interval, scale: float, interval: bool) -> str:
    text = _number(ci.mean, scale)
    if interval and math.isfinite(ci.half_width) and text != "-":
        text += f"±{_number(ci.half_width, scale)}"
    return text


def _columns_for(rows: dict[str, dict[str, Interval]]) -> list[str]:
    """The metrics that apply to an env (some value finite; time to goal always), in COLUMNS order."""
    return [m for m in COLUMNS if m == "time_to_goal" or any(r[m].n > 0 for r in rows.values())]


def env_tables(summary: dict[tuple[str, str], dict[str, Interval]]) -> dict[str, dict[str, dict[str, Interval]]]:
    """summary regrouped as env id -> policy -> metric -> interval."""
    tables: dict[str, dict[str, dict[str, Interval]]] = {}
    for (env_id, policy), metrics in summary.items():
        tables.setdefault(env_id, {})[policy] = metrics
    return tables


def table_cells(rows: dict[str, dict[str, Interval]], interval: bool) -> tuple[list[str], list[list[str]], list[str]]:
    """One env's table as (header, a row of cells per policy, the metrics shown)."""
    columns = _columns_for(rows)
    header = ["policy", "n", *(COLUMNS[m][0] for m in columns)]
    body = [[policy, str(r["success"].n), *(_cell(r[m], COLUMNS[m][1], interval) for m in columns)]
            for policy, r in rows.items()]
    return header, body, columns


def format_table(env_id: str, rows: dict[str, dict[str, Interval]], markdown: bool, interval: bool) -> str:
    """One env's table, policies as rows: aligned text, or Markdown."""
    header, body, _ = table_cells(rows, interval)
    if markdown:
        lines = [f"### {env_id}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(row) + " |" for row in body]
        return "\n".join(lines) + "\n"
    widths = [max(len(row[i]) for row in [header, *body]) for i in range(len(header))]

    def fmt(row: list[str]) -> str:
        return "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths)))

    return "\n".join([env_id, fmt(header), fmt(["-" * w for w in widths]), *(fmt(row) for row in body)]) + "\n"


def legend(columns: Sequence[str] | None = None) -> str:
    """Markdown list explaining each column."""
    names = COLUMNS if columns is None else columns
    return "\n".join(f"- **{COLUMNS[m][0]}**: {COLUMNS[m][2]}" for m in names) + "\n"


def _finite(x: float) -> float | None:
    """JSON has no NaN or infinity: write null."""
    return x if math.isfinite(x) else None


def _csv_value(x) -> str:
    return repr(float(x)) if isinstance(x, float) else str(x)


def episode_row(result: EpisodeResult) -> list[str]:
    """``result``'s row of episodes.csv: env, policy, seed and the METRIC_NAMES (floats by repr)."""
    return [result.env_id, result.policy, str(result.seed), *(_csv_value(result.metrics[m]) for m in METRIC_NAMES)]


def write_files(out: Path, results: Sequence[EpisodeResult], summary, notes: Sequence[str],
                command: str = "dfgym eval") -> list[Path]:
    """episodes.csv, aggregate.csv, results.json (reproducible), timing.csv, table.md, plots, and
    report.html (everything on one page; ``command``: the command line it shows)."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    path = out / "episodes.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["env", "policy", "seed", *METRIC_NAMES])
        w.writerows(episode_row(r) for r in results)
    written.append(path)
    path = out / "aggregate.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["env", "policy", "metric", "n", "mean", "ci95_half_width"])
        for (env_id, policy), metrics in summary.items():
            for m in METRIC_NAMES:
                ci = metrics[m]
                w.writerow([env_id, policy, m, ci.n, _csv_value(ci.mean), _csv_value(ci.half_width)])
    written.append(path)
    path = out / "timing.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["env", "policy", "seed", *(f"{m}_s" for m in TIMING_NAMES)])
        for r in results:
            w.writerow([r.env_id, r.policy, r.seed, *(_csv_value(r.metrics[m]) for m in TIMING_NAMES)])
    written.append(path)
    path = out / "results.json"
    document = {
        "notes": list(notes),
        "episodes": [{"env": r.env_id, "policy": r.policy, "seed": r.seed,
                      **{m: _finite(r.metrics[m]) for m in METRIC_NAMES}} for r in results],
        "aggregate": [{"env": e, "policy": p, **{m: {"mean": _finite(ci.mean), "ci95_half_width": _finite(ci.half_width), "n": ci.n}
                                                  for m, ci in metrics.items() if m in METRIC_NAMES}}
                      for (e, p), metrics in summary.items()],
    }
    path.write_text(json.dumps(document, indent=1) + "\n")
    written.append(path)
    path = out / "table.md"
    tables = env_tables(summary)
    text = "".join(format_table(e, rows, markdown=True, interval=True) + "\n" for e, rows in tables.items())
    path.write_text("\n".join(f"> {n}" for n in notes) + ("\n\n" if notes else "") + text + legend())
    written.append(path)
    plots = plot(out, results, summary)
    written += plots
    written.append(write_html(out / "report.html", results, summary, notes, command, plots))
    return written


def write_html(path: Path, results: Sequence[EpisodeResult], summary, notes: Sequence[str], command: str,
               plots: Sequence[Path]) -> Path:
    """report.html: per env its table (95% intervals), the column legend, its plot and videos."""
    from dfgym.html_report import Section, write_report

    sections = []
    for env_id, rows in env_tables(summary).items():
        header, body, columns = table_cells(rows, interval=True)
        name = env_id.split("/")[-1]
        media = [p for p in plots if p.stem == name] + [Path(r.video) for r in results if r.env_id == env_id and r.video]
        sections.append(Section(env_id, header, body, [(COLUMNS[m][0], COLUMNS[m][2]) for m in columns], media))
    return write_report(path, "dfgym eval", command, sections, notes)


_PLOTTED = ("success", "min_distance", "collision_steps", "danger_field_integral", "final_error", "passivity_slack")
_PLOTTED_WHERE_THEY_DIFFER = ("goals_reached", "peak_contact_force", "peak_force_human")
"""Also plotted for an env where their means differ between policies (the cycles' goals, forces)."""


def _differ(rows: dict[str, dict[str, Interval]], metric: str) -> bool:
    means = [r[metric].mean for r in rows.values() if math.isfinite(r[metric].mean)]
    return len(means) > 1 and max(means) > min(means)


def plot(out: Path, results: Sequence[EpisodeResult], summary) -> list[Path]:
    """One PNG per env: bars (mean, 95% interval where there are two or more seeds) of key
    metrics, and the first seed's danger field and distance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for env_id, rows in env_tables(summary).items():
        policies = list(rows)
        metrics = [*_PLOTTED, *(m for m in _PLOTTED_WHERE_THEY_DIFFER if _differ(rows, m))]
        columns = (len(metrics) + 3) // 2
        fig, axes = plt.subplots(2, columns, figsize=(4 * columns, 7), layout="constrained")
        panels = list(axes.flat)
        for ax, m in zip(panels, metrics):
            means = [rows[p][m].mean for p in policies]
            errors = [rows[p][m].half_width for p in policies]
            shown = [e if math.isfinite(e) else 0.0 for e in errors]
            ax.bar(policies, means, yerr=shown if any(math.isfinite(e) for e in errors) else None, capsize=4,
                   color="tab:blue", alpha=0.8)
            ax.set_title(COLUMNS[m][0])
            ax.tick_params(axis="x", rotation=30)
        series = panels[len(metrics):len(metrics) + 2]
        for ax, key, label in ((series[0], "danger_field", "danger field"), (series[1], "min_distance", "min distance (m)")):
            for p in policies:
                first = next(r for r in results if r.env_id == env_id and r.policy == p)
                ax.plot(first.series["time"], first.series[key], label=f"{p} (seed {first.seed})", lw=1)
            ax.set_xlabel("time (s)")
            ax.set_title(label)
            ax.legend(fontsize=7)
        series[0].set_yscale("log")
        for ax in panels[len(metrics) + 2:]:
            ax.axis("off")
        seeds = min(r["success"].n for r in rows.values())
        fig.suptitle(f"{env_id}: mean and 95% interval over seeds" if seeds > 1 else
                     f"{env_id}: one seed, so no intervals (the bars are that seed's values)")
        path = out / f"{env_id.split('/')[-1]}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths
