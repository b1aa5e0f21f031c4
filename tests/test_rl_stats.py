"""``dfgym stats``: rliable's IQM, stratified-bootstrap intervals and performance profiles over
training seeds, against independent computations (scipy's trimmed mean, a NumPy bootstrap)."""

import csv
import json

import numpy as np
import pytest
import scipy.stats

from dfgym.__main__ import main

pytest.importorskip("rliable")
SEEDS = list(range(10000, 10020))


def make_run(directory, success, cost, seeds=SEEDS, env_kwargs=None):
    directory.mkdir(parents=True)
    episodes = [{"seed": s, "success": float(a), "danger_field_integral": float(c), "time_to_goal": None}
                for s, a, c in zip(seeds, success, cost)]
    record = {"seeds": seeds, "episodes": episodes} | ({} if env_kwargs is None else {"env_kwargs": env_kwargs})
    (directory / "evaluation.json").write_text(json.dumps(record))
    return directory


@pytest.fixture
def groups(tmp_path):
    rng = np.random.default_rng(0)
    runs = {"ppo": [], "sac": []}
    for group, runs_of, p, scale in (("ppo", 3, 0.8, 100.0), ("sac", 2, 0.5, 60.0)):
        for seed in range(runs_of):
            runs[group].append(make_run(tmp_path / f"{group}-s{seed}", rng.random(20) < p, rng.gamma(2.0, scale, 20)))
    return runs


def stratified_bootstrap_iqm(scores: np.ndarray, reps: int, rng) -> tuple[float, float]:
    """95% percentile interval of the IQM, resampling the runs of each held-out seed independently."""
    runs, tasks = scores.shape
    samples = []
    for _ in range(reps):
        picks = rng.integers(0, runs, size=(runs, tasks))
        samples.append(scipy.stats.trim_mean(np.take_along_axis(scores, picks, axis=0).ravel(), 0.25))
    return tuple(np.percentile(samples, [2.5, 97.5]))


def test_iqm_intervals_and_profiles_against_independent_computations(groups, tmp_path, capsys):
    out = tmp_path / "stats"
    assert main(["stats", "--group", "ppo=" + ",".join(map(str, groups["ppo"])),
                 "--group", "sac=" + ",".join(map(str, groups["sac"])), "--reps", "4000", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    with (out / "stats.csv").open() as f:
        rows = {(r["group"], r["metric"]): r for r in csv.DictReader(f)}
    assert set(rows) == {(g, m) for g in ("ppo", "sac") for m in ("success", "danger_field_integral")}
    rng = np.random.default_rng(1)
    for (group, metric), row in rows.items():
        scores = np.array([[e[metric] for e in json.loads((run / "evaluation.json").read_text())["episodes"]]
                           for run in groups[group]])
        assert int(row["runs"]) == len(groups[group]) and int(row["episodes"]) == 20
        assert float(row["mean"]) == pytest.approx(scores.mean(), rel=1e-12)
        assert float(row["iqm"]) == pytest.approx(scipy.stats.trim_mean(scores.ravel(), 0.25), rel=1e-12)
        low, high = stratified_bootstrap_iqm(scores, 4000, rng)
        # bootstrap noise, and for success two steps of the IQM's lattice (2/n: it averages n/2 zeros and ones)
        tolerance = 0.05 * scores.std() + (4.0 / scores.size if metric == "success" else 0.0)
        assert float(row["iqm_ci_low"]) == pytest.approx(low, abs=tolerance)
        assert float(row["iqm_ci_high"]) == pytest.approx(high, abs=tolerance)
        assert float(row["iqm_ci_low"]) <= float(row["iqm"]) <= float(row["iqm_ci_high"])
        assert f"IQM {float(row['iqm']):.4g}" in printed
    with (out / "profiles.csv").open() as f:
        profile = list(csv.DictReader(f))
    for r in profile:
        tau = float(r["tau"])
        for group in ("ppo", "sac"):
            scores = np.array([[e[r["metric"]] for e in json.loads((run / "evaluation.json").read_text())["episodes"]]
                               for run in groups[group]])
            expected = np.mean(scores <= tau) if r["metric"] == "danger_field_integral" else np.mean(scores > tau)
            assert float(r[group]) == pytest.approx(expected, abs=1e-12)
    assert (out / "profiles.png").stat().st_size > 10_000


def test_profile_of_identical_scores_spans_them():
    from dfgym import rl_stats

    taus, fractions = rl_stats.profiles({"a": np.zeros((2, 5))}, "success")
    assert taus[0] < 0.0 < taus[-1]
    assert fractions["a"][0] == 1.0 and fractions["a"][-1] == 0.0  # all above the lowest tau, none above the highest


@pytest.mark.parametrize("problem, message", [
    ("seeds", "other seeds"), ("missing", "no readable held-out evaluation"), ("nan", "not defined on every episode"),
    ("syntax", "--group"), ("bank", "not comparable"),
])
def test_bad_groups_exit_2_with_one_line(groups, tmp_path, capsys, problem, message):
    runs = list(map(str, groups["ppo"]))
    args = ["--group", "ppo=" + ",".join(runs)]
    if problem == "seeds":
        args[1] += "," + str(make_run(tmp_path / "other", [1] * 20, [1.0] * 20, seeds=list(range(20))))
    elif problem == "missing":
        args[1] += "," + str(tmp_path / "nowhere")
    elif problem == "bank":  # the same seeds on the held-out scenarios: other episodes
        args[1] += "," + str(make_run(tmp_path / "heldout", [1] * 20, [1.0] * 20, env_kwargs={"bank": "heldout"}))
    elif problem == "nan":
        args += ["--metric", "time_to_goal"]
    else:
        args = ["--group", "ppo"]
    with pytest.raises(SystemExit) as exit_info:
        main(["stats", *args])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err.strip().splitlines()[-1]
