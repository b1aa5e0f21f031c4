"""``dfgym eval``: argument errors, SB3 files, and short end-to-end runs that are reproducible."""

import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import dfgym
from dfgym.__main__ import main

ENV = "dfgym/PlanarReach-v1"


def run_cli(*args):
    return main(["eval", "--no-progress", *args])


def error_of(capsys, *args) -> str:
    with pytest.raises(SystemExit) as exit_info:
        run_cli(*args)
    assert exit_info.value.code == 2
    return capsys.readouterr().err


def test_unknown_env_lists_ids(capsys):
    err = error_of(capsys, "--env", "dfgym/Nope-v0")
    assert "unknown env id" in err and "'dfgym/Nope-v0'" in err
    assert all(env_id in err for env_id in dfgym.ENV_IDS)


def test_unknown_policy_lists_policies(capsys):
    err = error_of(capsys, "--env", ENV, "--policy", "magic")
    assert "unknown policy" in err
    for name in ("passivity", "firas", "pd", "random", "PATH.zip:ALGO"):
        assert name in err


def test_corrupt_zip(capsys, tmp_path):
    bad = tmp_path / "agent.zip"
    bad.write_bytes(b"this is not a zip file")
    err = error_of(capsys, "--env", ENV, "--policy", f"{bad}:ppo")
    assert "not a valid Stable-Baselines3 PPO model" in err


@pytest.mark.parametrize("args, message", [
    (("--policy", "agent.zip"), "say which SB3 algorithm"),
    (("--policy", "missing.zip:ppo"), "no such file"),
    (("--policy", "agent.zip:dqn_xl"), "unknown SB3 algorithm"),
    (("--episodes", "0"), "--episodes must be >= 1"),
    (("--jobs", "0"), "--jobs must be >= 1"),
    (("--max-steps", "0"), "--max-steps must be >= 1"),
    (("--video",), "--video needs --out"),
    (("--seeds", "-5"), "--seeds must be distinct integers >= 0"),
    (("--seeds", "1", "1"), "--seeds must be distinct integers >= 0"),
    (("--out", __file__), "exists and is not a directory"),
    (("--env-kwargs", 'eps="0.1"'), "eps must be a real number, got '0.1'"),
    (("--env-kwargs", "colour=red"), "unknown env parameter(s) 'colour'"),
    (("--env-kwargs", "eps"), "expected KEY=VALUE"),
    (("--env-kwargs", "eps=0.1", "eps=0.2"), "eps given twice"),
    (("--policy", "passivity", "--policy-params", "alfa=2"), "unexpected keyword argument 'alfa'"),
    (("--policy", "passivity", "--policy-params", "alpha=200"), "with --policy-params alpha=200: alpha = 200.0: above"),
    (("--policy", "passivity", "--env-kwargs", "eps=1e-4"), "passivity on dfgym/PlanarReach-v1 with --env-kwargs eps=0.0001: eps"),
])
def test_bad_arguments(capsys, args, message):
    assert message in error_of(capsys, "--env", ENV, *args)


def test_module_entry_point():
    done = subprocess.run([sys.executable, "-m", "dfgym", "eval", "--env", "nope"], capture_output=True, text=True)
    assert done.returncode == 2 and "unknown env id" in done.stderr


def test_two_episodes_reproducible_across_runs_and_jobs(tmp_path, capsys):
    args = ["--env", ENV, "--policy", "passivity", "--policy", "random", "--seeds", "3", "--max-steps", "40"]
    assert run_cli(*args, "--jobs", "1", "--out", str(tmp_path / "a")) == 0
    printed = capsys.readouterr().out
    assert ENV in printed and "passivity" in printed and "random" in printed
    assert "every episode capped at 40 steps" in printed
    assert run_cli(*args, "--jobs", "2", "--out", str(tmp_path / "b")) == 0
    lines = (tmp_path / "a" / "episodes.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[1].startswith(f"{ENV},passivity,3,40.0,")
    for name in ("episodes.csv", "aggregate.csv", "results.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    # the non-reproducible outputs: one timing row per episode, a table naming both policies, a PNG
    timing = (tmp_path / "a" / "timing.csv").read_text().splitlines()
    assert len(timing) == 3 and all(row.startswith(f"{ENV},") for row in timing[1:])
    assert {row.split(",")[1] for row in timing[1:]} == {"passivity", "random"}
    table = (tmp_path / "a" / "table.md").read_text()
    assert "passivity" in table and "random" in table
    assert (tmp_path / "a" / "PlanarReach-v1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sb3_model_on_flattened_observations(tmp_path, capsys):
    from gymnasium.wrappers import FlattenObservation
    from stable_baselines3 import PPO

    env = FlattenObservation(gym.make(ENV))
    path = tmp_path / "ppo_planar.zip"
    PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu").save(path)
    env.close()
    assert run_cli("--env", ENV, "--policy", f"{path}:ppo", "--seeds", "0", "--max-steps", "10", "--jobs", "1") == 0
    assert "ppo:ppo_planar" in capsys.readouterr().out


def test_irb140_cycle_safety_columns_against_pybullet(tmp_path, capsys):
    """``dfgym eval`` on the human env: the PFL and SSM columns of episodes.csv are numbers, and
    the SSM time equals one recomputed here from PyBullet (link-frame speeds, uncapped closest
    points to the human) with S_p by hand, on the same seeded episode run in this process."""
    import csv

    import numpy as np
    import pybullet as p
    from test_recorder import protective_separation

    from dfgym.policies import PassivityController

    env_id, steps = "dfgym/IRB140Cycle-v1", 2500  # 10 s: section 6's human walks in at 7 s and starts working
    assert run_cli("--env", env_id, "--policy", "passivity", "--seeds", "0", "--max-steps", str(steps),
                   "--env-kwargs", "human_script=walk_in_and_leave", "--jobs", "1", "--out", str(tmp_path)) == 0
    with (tmp_path / "episodes.csv").open() as f:
        row = next(csv.DictReader(f))
    env = gym.make(env_id, human_script="walk_in_and_leave")
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    cid, body = base.world.id, base.arm.body
    links = list(range(p.getNumJoints(body, physicsClientId=cid)))
    policy = PassivityController.from_env(env)
    below, contacts = 0, 0
    for _ in range(steps):
        obs, *_ = env.step(policy.predict(obs)[0])
        speed = 0.0
        for s in p.getLinkStates(body, links, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=cid):
            com, frame, v, w = (np.array(s[i]) for i in (0, 4, 6, 7))
            speed = max(speed, np.linalg.norm(v + np.cross(w, frame - com)))
        base.cell.sync()  # the human's bodies wait parked where the robot cannot reach them
        distance = base.world.min_distance(body, base.human.body_ids, 10.0)  # PyBullet's closest points
        below += distance < protective_separation(speed)
        contacts += sum(c[2] in base.human.regions for c in p.getContactPoints(bodyA=body, physicsClientId=cid))
    env.close()
    assert float(row["steps"]) == steps
    assert below > 0  # the human came within S_p
    assert float(row["ssm_time_below"]) == pytest.approx(below * base.control_dt, abs=1e-9)
    pfl = (float(row["pfl_violation_steps"]), float(row["pfl_head_contacts"]), float(row["pfl_worst_ratio"]))
    if contacts == 0:  # as measured: no human contact in the first 10 s, so PFL counts nothing
        assert pfl == (0, 0, 0)
    else:  # contact speeds are checked against Pinocchio in test_recorder.py
        assert all(np.isfinite(pfl)) and pfl[0] >= 0


def test_env_option_keeps_the_default_agents_on_their_own_env(capsys):
    """``--env`` without ``--policy``: the built-ins and the agents trained on that env only."""
    assert main(["eval", "--env", "IRB140Reach-v1", "--seeds", "0", "--max-steps", "3", "--jobs", "1",
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "ppo-irb140" in out and "passivity" in out and "random" in out
    assert "ppo-planar" not in out and "sac-planar" not in out


def test_env_kwargs_and_policy_params_reach_the_episodes(tmp_path):
    base = ["eval", "--env", "PlanarReach-v1", "--policy", "passivity", "--seeds", "0", "--max-steps", "300",
            "--jobs", "1", "--no-progress"]
    outs = {}
    for name, extra in (("default", []), ("eps", ["--env-kwargs", "eps=0.3"]),
                        ("alpha", ["--policy-params", "alpha=0.5"]), ("explicit", ["--env-kwargs", "eps=0.1"])):
        assert main([*base, *extra, "--out", str(tmp_path / name)]) == 0
        outs[name] = (tmp_path / name / "episodes.csv").read_text()
    assert outs["eps"] != outs["default"] and outs["alpha"] != outs["default"]
    assert ",passivity(alpha=0.5),0," in outs["alpha"]  # the row says which parameters it ran
    assert outs["explicit"] == outs["default"]  # eps 0.1 is the planar default


def test_video_overlay_shows_time_and_danger_field(tmp_path):
    """The caption is drawn on each frame (the overlay's pixels differ from the bare frame)
    and names the time and the danger field; a caption per frame is required."""
    from PIL import Image

    from dfgym.video import caption, write_video

    frames = [np.full((120, 160, 3), 40 * i, dtype=np.uint8) for i in range(3)]
    captions = [caption(0.004 * i, {"danger_field": 12.5 + i, "contact_force_human": 3.0 * i}) for i in range(3)]
    assert captions[0] == "t =   0.00 s   DF =     12.5"
    assert captions[2].endswith("contact: human 6 N")
    bare = write_video(frames, tmp_path / "bare", fps=10, fmt="gif")
    captioned = write_video(frames, tmp_path / "on", fps=10, captions=captions, fmt="gif")
    with Image.open(bare) as a, Image.open(captioned) as b:
        assert a.n_frames == b.n_frames == 3
        a.seek(1)
        b.seek(1)
        top_left = (0, 0, 80, 30)
        assert np.abs(np.asarray(a.convert("RGB").crop(top_left), dtype=int)
                      - np.asarray(b.convert("RGB").crop(top_left), dtype=int)).max() > 100
    with pytest.raises(ValueError, match="captions"):
        write_video(frames, tmp_path / "bad", fps=10, captions=captions[:2])


def test_one_seed_plot_says_it_has_no_intervals(tmp_path, monkeypatch):
    """With one seed the plot draws no interval caps and says why; the cycles' goals and the
    contact forces are plotted where the policies differ in them."""
    from dfgym.metrics import mean_interval
    from dfgym.report import _differ

    rows = {"a": {"goals_reached": mean_interval([8.0])}, "b": {"goals_reached": mean_interval([6.0])},
            "c": {"goals_reached": mean_interval([float("nan")])}}
    assert _differ(rows, "goals_reached")
    rows["b"]["goals_reached"] = mean_interval([8.0])
    assert not _differ(rows, "goals_reached")
    from matplotlib.figure import Figure

    titles, save = [], Figure.savefig

    def savefig(fig, *args, **kwargs):
        titles.append(fig._suptitle.get_text() if fig._suptitle is not None else "")
        caps = [line for ax in fig.axes for line in ax.lines if line.get_marker() == "_"]
        titles.append(f"caps {len(caps)}")
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    assert run_cli("--env", ENV, "--policy", "pd", "--policy", "random", "--seeds", "0", "--max-steps", "20",
                   "--out", str(tmp_path)) == 0
    assert (tmp_path / "PlanarReach-v1.png").stat().st_size > 10_000
    assert titles == ["dfgym/PlanarReach-v1: one seed, so no intervals (the bars are that seed's values)", "caps 0"]


def test_dict_observation_agent_with_the_wrong_algo_exits_2(tmp_path, capsys):
    """A Dict-observation PPO file named as another algorithm: one line saying which it holds
    (SAC's loader would fail deep in its replay buffer; A2C's would load it silently)."""
    from stable_baselines3 import PPO

    env = gym.make(ENV)
    PPO("MultiInputPolicy", env, n_steps=32, batch_size=32, n_epochs=1, device="cpu", seed=0).save(tmp_path / "dict")
    env.close()
    for algo in ("sac", "td3", "a2c"):
        err = error_of(capsys, "--env", ENV, "--policy", f"{tmp_path / 'dict.zip'}:{algo}", "--max-steps", "5")
        assert err.strip().splitlines()[-1].endswith(f"the file holds a PPO model; use {tmp_path / 'dict.zip'}:ppo")
        assert "Traceback" not in err
    assert run_cli("--env", ENV, "--policy", f"{tmp_path / 'dict.zip'}:ppo", "--seeds", "0", "--max-steps", "5") == 0


def test_video_is_mp4_with_ffmpeg_and_gif_without(tmp_path, monkeypatch):
    """MP4 (H.264, even frame size for yuv420p) through imageio-ffmpeg, its captioned frames
    decoded again; without an ffmpeg a GIF, and asking for MP4 then names the extra."""
    pytest.importorskip("imageio_ffmpeg")
    from dfgym import video

    frames = [np.full((121, 161, 3), 60 * i, dtype=np.uint8) for i in range(4)]
    path = video.write_video(frames, tmp_path / "v", fps=25, captions=["t = 1"] * 4)
    assert path.suffix == ".mp4"
    decode = subprocess.run([video.ffmpeg_binary(), "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                            capture_output=True, check=True)
    size = re.search(r"Video: h264.*?, (\d+)x(\d+)", decode.stderr.decode())
    width, height = int(size.group(1)), int(size.group(2))
    assert width % 2 == 0 == height % 2 and abs(width - 161) <= 1 and abs(height - 121) <= 1
    decoded = np.frombuffer(decode.stdout, np.uint8).reshape(-1, height, width, 3)
    assert len(decoded) == 4
    assert abs(float(decoded[3][60:].mean()) - 180.0) < 8.0  # the frame's grey level, below the caption
    monkeypatch.setattr(video, "ffmpeg_binary", lambda: None)
    assert video.write_video(frames, tmp_path / "g", fps=25).suffix == ".gif"
    with pytest.raises(ValueError, match="dfgym\\[video\\]"):
        video.write_video(frames, tmp_path / "m", fps=25, fmt="mp4")


NO_EXTRAS = '''
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {"minari", "imageio_ffmpeg", "rliable", "tensorboard", "h5py", "arch", "ray"}:
            raise ImportError(f"{name} blocked")
sys.meta_path.insert(0, Block())
from dfgym.__main__ import main
try:
    main(["rollout", "--env", "PlanarReach-v1", "--out", sys.argv[1] + "/data"])
except SystemExit as done:
    print("rollout exit", done.code)
sys.exit(main(["eval", "--env", "PlanarReach-v1", "--policy", "pd", "--seeds", "0", "--max-steps", "30", "--jobs", "1",
               "--no-progress", "--video", "--out", sys.argv[1] + "/eval"]))
'''


def test_the_core_install_needs_no_optional_extra(tmp_path):
    """With Minari, imageio-ffmpeg, rliable, TensorBoard and Ray missing, dfgym eval --video
    runs (a GIF unless an ffmpeg is on the PATH) and writes report.html; rollout names its extra."""
    import shutil

    result = subprocess.run([sys.executable, "-c", NO_EXTRAS, str(tmp_path)], capture_output=True, text=True,
                            cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "rollout exit 2" in result.stdout and "pip install 'dfgym[data]'" in result.stderr
    assert (tmp_path / "eval" / "report.html").is_file()
    expected = ".mp4" if shutil.which("ffmpeg") else ".gif"
    assert [p.suffix for p in (tmp_path / "eval" / "videos").iterdir()] == [expected]
