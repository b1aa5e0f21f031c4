"""``dfgym rollout``: Minari datasets that replay exactly, reproducible files, bad arguments,
and behaviour cloning from a dataset that ``dfgym eval`` then scores."""

import csv
import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from dfgym.__main__ import main

minari = pytest.importorskip("minari")

ENV = "dfgym/PlanarReach-v1"
DATASET = "dfgym/PlanarReach-v1/passivity-v0"
SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def rollout(root: Path, *args: str) -> None:
    assert main(["rollout", "--env", "PlanarReach-v1", "--no-progress", "--out", str(root), *args]) == 0


@pytest.fixture(scope="module")
def planar_dataset(tmp_path_factory):
    """The acceptance command's dataset: 2 episodes of at most 200 steps of the passivity controller."""
    root = tmp_path_factory.mktemp("datasets")
    rollout(root, "--policy", "passivity", "--episodes", "2", "--max-steps", "200", "--jobs", "1")
    return root


def load(root: Path, monkeypatch, dataset_id: str = DATASET):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return minari.load_dataset(dataset_id)


def test_dataset_replays_in_the_env_step_for_step(planar_dataset, monkeypatch):
    """minari.load_dataset opens 2 episodes; stepping the recovered env from each episode's seed
    with its actions gives its observations, rewards, flags and infos bit for bit, V of eq 10
    is the controller's storage function, and the cost is control_dt times the danger field."""
    from dfgym.policies import make_policy

    dataset = load(planar_dataset, monkeypatch)
    assert dataset.total_episodes == 2 and dataset.total_steps == 400
    env = dataset.recover_environment()
    assert env.spec.id == ENV and env.spec.kwargs == gym.spec(ENV).kwargs
    for seed, episode in zip((0, 1), dataset.iterate_episodes()):
        controller = make_policy("passivity", env)
        assert len(episode.actions) == 200 and len(episode.observations["q"]) == 201
        assert episode.actions.dtype == np.float32 and not episode.terminations.any()
        assert episode.truncations.tolist() == [False] * 199 + [True]  # cut at --max-steps
        obs, info = env.reset(seed=seed)
        for t in range(201):
            if t:
                obs, reward, terminated, truncated, info = env.step(episode.actions[t - 1])
                assert reward == episode.rewards[t - 1] and terminated == episode.terminations[t - 1]
            for key, value in obs.items():
                assert np.array_equal(episode.observations[key][t], value), (seed, t, key)
            for key, value in info.items():
                assert episode.infos[key][t] == value, (seed, t, key)
            assert episode.infos["storage"][t] == controller.storage(obs)
            assert episode.infos["cost"][t] == pytest.approx(0.004 * episode.infos["danger_field"][t], rel=1e-12)
        first = make_policy("passivity", env).predict({k: v[0] for k, v in episode.observations.items()})[0]
        assert np.array_equal(first.astype(np.float32), episode.actions[0])  # what the controller did
    env.close()


def same_files(a: Path, b: Path) -> None:
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert files and files == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    for name in files:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_same_seeds_same_dataset_files_whatever_jobs(planar_dataset, tmp_path):
    rollout(tmp_path / "2", "--policy", "passivity", "--episodes", "2", "--max-steps", "200", "--jobs", "2")
    same_files(planar_dataset, tmp_path / "2")
    # a trained agent (SB3, torch) too
    for jobs in ("1", "2"):
        rollout(tmp_path / f"ppo{jobs}", "--policy", "ppo-planar", "--episodes", "2", "--max-steps", "100", "--jobs", jobs)
    same_files(tmp_path / "ppo1", tmp_path / "ppo2")


@pytest.mark.parametrize("args, message", [
    (["--dataset-id", DATASET], "exists"),
    (["--dataset-id", "not an id!"], "not a Minari dataset id"),
    (["--policy", "random", "--policy-params", "alpha=1"], "not a built-in controller"),
    (["--policy", "passivity", "--policy-params", "alpha=-1"], "--policy-params"),
    (["--seeds", "-1"], "--seeds"),
    (["--env-kwargs", "eps=-1"], "--env-kwargs"),
])
def test_bad_rollout_arguments_exit_2_with_one_line(planar_dataset, capsys, args, message):
    with pytest.raises(SystemExit) as exit_info:
        main(["rollout", "--env", "PlanarReach-v1", "--out", str(planar_dataset), *args])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and err[-1].startswith("dfgym rollout: error:")


def test_behaviour_cloning_from_a_dataset_scored_by_eval(tmp_path, monkeypatch, capsys):
    """scripts/bc_from_dataset.py fits the passivity controller's actions (R^2 of the saved,
    folded policy on the dataset's own observations) and dfgym eval scores the result."""
    rollout(tmp_path / "data", "--policy", "passivity", "--episodes", "2", "--max-steps", "1500", "--jobs", "1")
    script = importlib.util.spec_from_file_location("bc_from_dataset", SCRIPTS / "bc_from_dataset.py")
    bc = importlib.util.module_from_spec(script)
    script.loader.exec_module(bc)
    r2 = bc.fit(load(tmp_path / "data", monkeypatch), tmp_path / "bc", epochs=300)
    assert r2 > 0.9
    assert main(["eval", "--env", "PlanarReach-v1", "--policy", str(tmp_path / "bc"), "--seeds", "0",
                 "--max-steps", "100", "--jobs", "1", "--no-progress", "--out", str(tmp_path / "eval")]) == 0
    with (tmp_path / "eval" / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["policy"] for r in rows] == ["ppo:bc"] and float(rows[0]["steps"]) == 100


def test_failed_rollout_leaves_nothing_behind(tmp_path, monkeypatch):
    """An episode that fails: no dataset, no staged videos; the same id then works."""
    import dfgym.datasets

    def failing(task):
        raise RuntimeError("worker failed")

    monkeypatch.setattr(dfgym.datasets, "record_episode", failing)
    with pytest.raises(RuntimeError, match="worker failed"):
        dfgym.datasets.rollout(ENV, "pd", [7], 10, tmp_path, video=True, progress=False)
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == []
    monkeypatch.undo()
    dfgym.datasets.rollout(ENV, "pd", [0], 10, tmp_path, video=True, progress=False)
    assert [p.name for p in (tmp_path / "dfgym/PlanarReach-v1/pd-v0/videos").iterdir()] == ["PlanarReach-v1_pd_seed0.mp4"]


@pytest.mark.parametrize("kwargs, message", [({"seeds": []}, "seeds"), ({"seeds": [1, 1]}, "seeds"),
                                             ({"max_steps": 0}, "max_steps")])
def test_rollout_api_checks_its_arguments(tmp_path, kwargs, message):
    import dfgym

    with pytest.raises(ValueError, match=message):
        dfgym.rollout(ENV, "pd", **{"seeds": [0], "root": tmp_path, **kwargs})


def test_rollout_video_and_env_kwargs(tmp_path, monkeypatch):
    """--video: an MP4 per episode, a frame per 1/25 s of simulated time; --env-kwargs are in the
    recorded spec, so the recovered env is the one that ran."""
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    rollout(tmp_path, "--policy", "pd", "--seeds", "3", "--max-steps", "100", "--jobs", "1", "--video",
            "--env-kwargs", "eps=0.3")
    videos = list((tmp_path / "dfgym/PlanarReach-v1/pd-v0/videos").iterdir())
    assert [v.name for v in videos] == ["PlanarReach-v1_pd_seed3.mp4"]
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(videos[0]))
    assert frames == 1 + 100 // 10  # t = 0, then every 10 control steps of 4 ms
    env = load(tmp_path, monkeypatch, "dfgym/PlanarReach-v1/pd-v0").recover_environment()
    assert env.unwrapped.danger_field_params.eps == 0.3
    env.close()
