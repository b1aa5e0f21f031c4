"""``dfgym sweep``: parameter parsing, the points, routing to env or policy, the Pareto front,
and a short end-to-end sweep whose episodes equal ``dfgym eval``'s at the same parameters."""

import csv
import math

import numpy as np
import pytest

from dfgym import sweep
from dfgym.__main__ import main
from dfgym.policy_specs import parse_policy

ENV = "dfgym/PlanarReach-v1"


def error_of(capsys, *args) -> str:
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "--no-progress", *args])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    return err[-1]


def test_axes_parse_values_and_ranges():
    assert sweep.parse_axis("eps=0.1,0.2") == sweep.Axis("eps", values=(0.1, 0.2))
    assert sweep.parse_axis("k_d=5") == sweep.Axis("k_d", values=(5,))
    assert sweep.parse_axis("alpha=1:25") == sweep.Axis("alpha", low=1.0, high=25.0)
    assert sweep.parse_axis("eps=0.05:0.5:log") == sweep.Axis("eps", low=0.05, high=0.5, log=True)
    for bad, message in (("eps", "KEY=V1"), ("eps=", "KEY=V1"), ("1x=2", "KEY=V1"), ("eps=0.1,0.1", "twice"),
                         ("eps=2:1", "LOW < HIGH"), ("eps=0:1:log", "LOW > 0"), ("eps=a:b", "numbers"),
                         ("eps=1:2:lin", "LOW:HIGH:log")):
        with pytest.raises(ValueError, match=message):
            sweep.parse_axis(bad)


def test_grid_is_every_combination_first_axis_slowest():
    axes = [sweep.parse_axis("a=1,2"), sweep.parse_axis("b=x,y,z")]
    assert sweep.points(axes) == [{"a": a, "b": b} for a in (1, 2) for b in ("x", "y", "z")]
    with pytest.raises(ValueError, match="twice"):
        sweep.points([sweep.parse_axis("a=1"), sweep.parse_axis("a=2")])
    with pytest.raises(ValueError, match="needs --sample"):
        sweep.points([sweep.parse_axis("a=1:2")])


def test_sample_is_seeded_and_within_its_ranges():
    axes = [sweep.parse_axis("a=1:3"), sweep.parse_axis("b=0.01:10:log"), sweep.parse_axis("c=4,5")]
    drawn = sweep.points(axes, sample=400, seed=7)
    assert drawn == sweep.points(axes, sample=400, seed=7) != sweep.points(axes, sample=400, seed=8)
    a, b = np.array([p["a"] for p in drawn]), np.array([p["b"] for p in drawn])
    assert 1.0 <= a.min() and a.max() <= 3.0 and abs(a.mean() - 2.0) < 0.1
    # log-uniform: log10 b uniform on [-2, 1], so half of the draws lie below 10^-0.5
    assert 0.01 <= b.min() and b.max() <= 10.0 and abs(np.mean(b < 10 ** -0.5) - 0.5) < 0.08
    assert {p["c"] for p in drawn} == {4, 5}
    with pytest.raises(ValueError, match="--sample"):
        sweep.points(axes, sample=0)


def test_sample_of_a_grid_draws_distinct_points():
    axes = [sweep.parse_axis("a=1,2,3"), sweep.parse_axis("b=x,y")]
    grid = sweep.points(axes)
    drawn = sweep.points(axes, sample=6, seed=3)
    assert sorted(map(str, drawn)) == sorted(map(str, grid))  # all six, each once
    some = sweep.points(axes, sample=4, seed=3)
    assert len({str(p) for p in some}) == 4 and all(p in grid for p in some)
    assert some == sweep.points(axes, sample=4, seed=3) != sweep.points(axes, sample=4, seed=4)
    with pytest.raises(ValueError, match="only 6 points"):
        sweep.points(axes, sample=7)


def skyline(times, safety, higher_is_safer):
    """Non-dominated points by the sort-and-scan algorithm: by time (then by safety), keep a
    point if it is safer than every faster one kept so far (an oracle independent of the
    pairwise definition in dfgym.sweep)."""
    sign = -1.0 if higher_is_safer else 1.0
    order = sorted((t, sign * s, i) for i, (t, s) in enumerate(zip(times, safety))
                   if math.isfinite(t) and math.isfinite(s))
    kept, best = set(), math.inf
    for _, c, i in order:
        if c < best:
            kept.add(i)
            best = c
    # points equal to a kept one (same time and safety) are not dominated either
    values = {(t, c) for t, c, i in order if i in kept}
    return [math.isfinite(t) and math.isfinite(s) and (t, sign * s) in values for t, s in zip(times, safety)]


@pytest.mark.parametrize("higher_is_safer", [False, True])
def test_pareto_front_against_a_skyline_scan(higher_is_safer):
    rng = np.random.default_rng(11)
    for _ in range(300):
        n = int(rng.integers(1, 12))
        times = rng.integers(0, 6, n).astype(float)  # ties on purpose
        safety = rng.integers(0, 6, n).astype(float)
        times[rng.random(n) < 0.15] = math.nan  # points that never reached the goal
        assert sweep.pareto_front(times, safety, higher_is_safer) == skyline(times, safety, higher_is_safer)


def route(spec, point):
    return sweep.route(ENV, spec, point, sweep.env_keys(ENV, point))


def test_keys_go_to_the_env_or_the_policy_and_bad_ones_fail_before_running():
    spec = parse_policy("passivity")
    assert sweep.env_keys(ENV, {"eps": 0.2, "alpha": 5.0}) == {"eps"}
    assert route(spec, {"eps": 0.2, "alpha": 5.0}) == ((("eps", 0.2),), (("alpha", 5.0),))
    with pytest.raises(ValueError, match="bogus"):
        route(spec, {"bogus": 1.0})
    with pytest.raises(ValueError, match="eps=-1.0 on"):
        route(spec, {"eps": -1.0})
    with pytest.raises(ValueError, match="alpha=-3.0 for passivity"):
        route(spec, {"alpha": -3.0})
    with pytest.raises(ValueError, match="takes no parameters"):
        route(parse_policy("random"), {"alpha": 1.0})
    # an env keyword with a bad value is the env's error, not sent on to the policy
    with pytest.raises(ValueError, match="max_episode_steps='x' on dfgym/PlanarReach-v1"):
        sweep.env_keys(ENV, {"max_episode_steps": "x"})
    for key in sweep.NOT_SWEPT:
        with pytest.raises(ValueError, match=f"--param {key}: not a sweep parameter"):
            sweep.env_keys(ENV, {key: 0.01})


def test_values_are_literals_brackets_included_and_equal_values_are_refused():
    assert sweep.parse_axis("k_d=[5,5],[10,10]").values == ([5, 5], [10, 10])
    assert sweep.parse_axis("human_script=walk_in_and_leave,varied_walk_in").values == (
        "walk_in_and_leave", "varied_walk_in")
    with pytest.raises(ValueError, match="twice"):
        sweep.parse_axis("alpha=1,1.0")


def test_a_failed_seed_counts_at_its_episode_end():
    """A point that reaches the goal fast on one seed of two and never on the other is not
    faster than one that reaches it on both, a little slower."""
    from dfgym.evaluation import EpisodeResult
    from dfgym.metrics import METRIC_NAMES

    def result(t_goal, end, min_distance):
        metrics = dict.fromkeys(METRIC_NAMES, 0.0) | {"time_to_goal": t_goal, "min_distance": min_distance,
                                                         "success": float(math.isfinite(t_goal))}
        metrics |= {"compute_median": 0.0, "compute_worst": 0.0}
        return EpisodeResult(ENV, "pd", 0, metrics, {"time": np.linspace(0.004, end, 10)}, None)

    lucky = [result(2.0, 60.0, 0.1), result(math.nan, 60.0, 0.1)]
    steady = [result(10.0, 10.0, 0.1), result(12.0, 12.0, 0.1)]
    summary = sweep.summarise([*lucky, *steady], 2)
    assert summary[0][sweep.SWEEP_TIME].mean == pytest.approx(31.0)
    assert summary[0]["time_to_goal"].mean == 2.0  # over the successful seed only
    assert summary[1][sweep.SWEEP_TIME].mean == pytest.approx(11.0)
    assert sweep.front_of(summary, "min_distance") == [False, True]


def read_rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_sweep_writes_its_points_and_matches_eval_at_one_point(tmp_path, capsys):
    args = ["sweep", "--no-progress", "--env", "PlanarReach-v1", "--policy", "passivity", "--param", "eps=0.1,0.2",
            "--param", "alpha=1,5", "--seeds", "0", "1", "--max-steps", "150", "--jobs", "2"]
    assert main([*args, "--out", str(tmp_path / "sweep")]) == 0
    printed = capsys.readouterr().out
    assert "4 points x seeds 0, 1" in printed and "3 eps=0.2 alpha=5" in printed.replace("*", "")
    points = read_rows(tmp_path / "sweep" / "sweep.csv")
    assert [(p["eps"], p["alpha"]) for p in points] == [("0.1", "1"), ("0.1", "5"), ("0.2", "1"), ("0.2", "5")]
    assert (tmp_path / "sweep" / "pareto.png").stat().st_size > 10_000
    episodes = read_rows(tmp_path / "sweep" / "episodes.csv")
    assert len(episodes) == 8
    # the same point by dfgym eval: the same episodes, bit for bit
    assert main(["eval", "--no-progress", "--env", "PlanarReach-v1", "--policy", "passivity", "--seeds", "0", "1",
                 "--max-steps", "150", "--env-kwargs", "eps=0.2", "--policy-params", "alpha=5",
                 "--out", str(tmp_path / "eval")]) == 0
    evaluated = read_rows(tmp_path / "eval" / "episodes.csv")
    swept = [e for e in episodes if (e["eps"], e["alpha"]) == ("0.2", "5")]
    for e, s in zip(evaluated, swept):
        assert e["seed"] == s["seed"]
        for metric in ("min_distance", "danger_field_integral", "path_length", "max_storage_increase"):
            assert float(e[metric]) == float(s[metric]), metric
    # the point's mean in sweep.csv is the mean of its episodes
    assert float(points[3]["min_distance_mean"]) == pytest.approx(np.mean([float(s["min_distance"]) for s in swept]),
                                                                  rel=1e-15)
    # resuming a finished sweep runs nothing and writes the same files
    before = (tmp_path / "sweep" / "sweep.csv").read_bytes()
    assert main([*args, "--out", str(tmp_path / "sweep"), "--resume"]) == 0
    assert "8 episodes" in capsys.readouterr().out
    assert (tmp_path / "sweep" / "sweep.csv").read_bytes() == before


@pytest.mark.parametrize("args, message", [
    (["--param", "bogus=1,2"], "bogus"),
    (["--param", "eps=-1,0.1"], "eps=-1"),
    (["--param", "alpha=1:5"], "needs --sample"),
    (["--param", "alpha=1:5", "--sample", "0"], "--sample must be >= 1"),
    (["--param", "alpha=1,5", "--safety", "speed"], "--safety 'speed'"),
    (["--param", "alpha=1,5", "--seeds", "1", "1"], "--seeds must be distinct"),
    (["--param", "alpha=1,5", "--env", "Nope-v1"], "unknown env id"),
])
def test_bad_sweep_arguments_exit_2_with_one_line(capsys, tmp_path, args, message):
    base = ["--env", "PlanarReach-v1", "--policy", "passivity", "--out", str(tmp_path / "out")]
    assert message in error_of(capsys, *base, *args)
    assert not (tmp_path / "out" / "episodes").exists()
