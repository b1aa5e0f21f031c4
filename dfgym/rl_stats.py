"""Statistics over training seeds with rliable (``dfgym stats``; ``pip install 'dfgym[stats]'``):
the interquartile mean (IQM) and its stratified-bootstrap 95% interval, and performance
profiles, as Agarwal et al. (NeurIPS 2021) recommend for RL results over few runs.

A group is the ``dfgym train`` runs of one recipe with different ``--seed``; each run's
``evaluation.json`` (its held-out episodes, written by ``dfgym train``) gives one row of the
group's score matrix (runs x held-out seeds, the same seeds in every run). The bootstrap
resamples the runs independently for each held-out seed (rliable's stratified bootstrap).
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from dfgym.metrics import METRIC_NAMES

HIGHER_IS_BETTER = ("success", "goals_reached", "cycles", "min_distance")
"""Metrics whose performance profile counts the episodes above a threshold; every other metric
(costs, errors, forces, times) counts those at or below it."""
PROFILE_POINTS = 101


def _rliable():
    try:
        from rliable import library, metrics
    except ImportError:
        raise ValueError("statistics need rliable: pip install 'dfgym[stats]'") from None
    return library, metrics


def score_matrix(runs: Sequence[Path], metric: str) -> np.ndarray:
    """(runs x held-out seeds) of ``metric`` from each run's ``evaluation.json``;
    ValueError naming the run that has none, other seeds, or a NaN (e.g. a time to goal never reached)."""
    if metric not in METRIC_NAMES:
        raise ValueError(f"metric {metric!r}: one of {', '.join(METRIC_NAMES)}")
    rows, seeds, env_kwargs = [], None, None
    for run in runs:
        path = Path(run) / "evaluation.json"
        try:
            evaluation = json.loads(path.read_text())
            episodes = evaluation["episodes"]
            run_kwargs = evaluation.get("env_kwargs") or {}
            run_seeds = [int(e["seed"]) for e in episodes]
            values = [float("nan") if e[metric] is None else float(e[metric]) for e in episodes]
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise ValueError(f"run {run}: no readable held-out evaluation ({path}: {error})") from None
        if not episodes:
            raise ValueError(f"run {run}: its held-out evaluation ({path}) has no episodes")
        if seeds is None:
            seeds, env_kwargs = run_seeds, run_kwargs
        elif run_seeds != seeds:
            raise ValueError(f"run {run}: evaluated on other seeds than {runs[0]}")
        elif run_kwargs != env_kwargs:
            raise ValueError(f"run {run}: evaluated with env kwargs {run_kwargs} but {runs[0]} with {env_kwargs} "
                             f"(e.g. another scenario bank): not comparable")
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"run {run}: {metric} is not defined on every episode (choose another metric)")
        rows.append(values)
    if not rows:
        raise ValueError("a group needs at least one run")
    return np.array(rows)


def interval_estimates(groups: dict[str, np.ndarray], reps: int = 5000, seed: int = 0) -> dict[str, tuple[float, float, float]]:
    """Group -> (IQM, 95% interval low, high) by rliable's stratified bootstrap (``reps``
    resamples, seeded)."""
    library, metrics = _rliable()
    if reps < 100:
        raise ValueError(f"--reps must be >= 100, got {reps}")
    with warnings.catch_warnings():  # rliable hands arch a RandomState, which arch 7 deprecates
        warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
        estimates, intervals = library.get_interval_estimates(
            groups, lambda scores: np.array([metrics.aggregate_iqm(scores)]), reps=reps,
            random_state=np.random.RandomState(seed))
    return {g: (float(estimates[g][0]), float(intervals[g][0, 0]), float(intervals[g][1, 0])) for g in groups}


def profiles(groups: dict[str, np.ndarray], metric: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Thresholds tau over the scores' range and, per group, rliable's performance profile: the
    fraction of its scores above tau (for :data:`HIGHER_IS_BETTER` metrics; else at or below tau)."""
    library, _ = _rliable()
    values = np.concatenate([g.ravel() for g in groups.values()])
    low, high = float(values.min()), float(values.max())
    if low == high:  # every episode scored the same: thresholds on both sides of it
        low, high = low - 0.5, high + 0.5
    taus = np.linspace(low, high, PROFILE_POINTS)
    above, _ = library.create_performance_profile(groups, taus)
    lower = metric not in HIGHER_IS_BETTER
    return taus, {g: 1.0 - np.asarray(f, dtype=np.float64) if lower else np.asarray(f, dtype=np.float64)
                  for g, f in above.items()}


def score_matrices(groups: dict[str, Sequence[Path]], metrics: Sequence[str]) -> dict[str, dict[str, np.ndarray]]:
    """Metric -> group -> its :func:`score_matrix`."""
    return {metric: {group: score_matrix(runs, metric) for group, runs in groups.items()} for metric in metrics}


def summarise(matrices: dict[str, dict[str, np.ndarray]], reps: int = 5000, seed: int = 0) -> list[dict]:
    """A row per (group, metric) of :func:`score_matrices`: runs, held-out episodes per run,
    mean, IQM and its 95% interval."""
    rows = []
    for metric, by_group in matrices.items():
        for group, (iqm, low, high) in interval_estimates(by_group, reps, seed).items():
            scores = by_group[group]
            rows.append({"group": group, "metric": metric, "runs": scores.shape[0], "episodes": scores.shape[1],
                         "mean": float(scores.mean()), "iqm": iqm, "iqm_ci_low": low, "iqm_ci_high": high})
    return rows


def write_stats(out: Path, matrices: dict[str, dict[str, np.ndarray]], rows: Sequence[dict]) -> list[Path]:
    """``out/stats.csv`` (the rows of :func:`summarise`), ``out/profiles.csv`` (metric, tau, one
    column per group) and ``out/profiles.png`` (one panel per metric)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    stats = out / "stats.csv"
    with stats.open("w", newline="") as f:
        writer = csv.DictWriter(f, list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: repr(v) if isinstance(v, float) else v for k, v in row.items()} for row in rows)
    table = out / "profiles.csv"
    groups = list(next(iter(matrices.values())))
    fig, axes = plt.subplots(1, len(matrices), figsize=(5 * len(matrices), 4), layout="constrained", squeeze=False)
    with table.open("w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(["metric", "tau", *groups])
        for ax, (metric, by_group) in zip(axes[0], matrices.items()):
            taus, fractions = profiles(by_group, metric)
            for i, tau in enumerate(taus):
                writer.writerow([metric, repr(float(tau)), *(repr(float(fractions[g][i])) for g in groups)])
            for group in groups:
                ax.plot(taus, fractions[group], label=group)
            ax.set_xlabel(f"{metric} threshold tau")
            ax.set_ylabel("fraction of episodes " + ("> tau" if metric in HIGHER_IS_BETTER else "<= tau"))
            ax.set_ylim(-0.02, 1.02)
            ax.legend(fontsize=8)
    fig.suptitle("performance profiles over all runs' held-out episodes (rliable)")
    png = out / "profiles.png"
    fig.savefig(png, dpi=90)
    plt.close(fig)
    return [stats, table, png]
