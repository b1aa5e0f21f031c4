"""dfgym eval on Ray: a local Ray instance (2 CPUs) gives the episodes of the local executor.

Ray starts servers: every test runs its Ray part in a private network namespace holding only
loopback (``unshare -n``, then ``ip link set lo up``), and checks that Ray's addresses are
127.0.0.1, so that no traffic leaves the machine.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dfgym.__main__ import main

pytest.importorskip("ray")
if shutil.which("unshare") is None or shutil.which("ip") is None:
    pytest.skip("needs unshare and ip for a private network namespace", allow_module_level=True)

EVAL = ["eval", "--env", "PlanarReach-v1", "--policy", "pd", "--policy", "random", "--episodes", "3",
        "--max-steps", "200", "--no-progress"]


def in_private_network(code: str, cwd: Path) -> str:
    """Run Python ``code`` in a network namespace with only ``lo``, in ``cwd`` (not the checkout,
    whose ``dfgym/`` would shadow the installed package for the driver and Ray's workers); its stdout."""
    done = subprocess.run(["unshare", "-n", "sh", "-c", f"ip link set lo up && exec {sys.executable} -c \"$0\"",
                           textwrap.dedent(code)], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_eval_on_ray_writes_the_episodes_of_the_local_executor(tmp_path):
    assert main([*EVAL, "--jobs", "2", "--out", str(tmp_path / "local")]) == 0
    out = in_private_network(f"""
        import ray
        from dfgym.__main__ import main
        from dfgym.evaluation import ray_session
        with ray_session("local", 2):
            context = ray.get_runtime_context()
            addresses = {{context.gcs_address.split(":")[0], ray.util.get_node_ip_address()}}
            addresses |= {{node["NodeManagerAddress"] for node in ray.nodes()}}
            print("addresses", sorted(addresses))
            import os
            print("niceness", sorted(set(ray.get([ray.remote(lambda: os.nice(0)).remote() for _ in range(4)]))))
            assert main({[*EVAL, "--ray", "--out", str(tmp_path / "ray")]!r}) == 0
        """, tmp_path)
    assert "addresses ['127.0.0.1']" in out
    assert f"niceness [{os.nice(0)}]" in out  # a local instance's workers run at the driver's priority
    assert "with Ray (local)" in out
    for name in ("episodes.csv", "aggregate.csv", "results.json"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name


def test_sweep_on_ray_writes_the_points_of_the_local_executor(tmp_path):
    sweep = ["sweep", "--env", "PlanarReach-v1", "--policy", "passivity", "--param", "alpha=1,5", "--param",
             "eps=0.1,0.2", "--episodes", "2", "--max-steps", "100", "--no-progress", "--jobs", "2"]
    assert main([*sweep, "--out", str(tmp_path / "local")]) == 0
    out = in_private_network(f"""
        from dfgym.__main__ import main
        assert main({[*sweep, "--ray", "--out", str(tmp_path / "ray")]!r}) == 0
        """, tmp_path)
    assert "8 episodes" in out and "with Ray (local)" in out
    for name in ("sweep.csv", "episodes.csv"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name


def test_ray_is_named_when_missing(monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "ray" else real(name, *a))
    with pytest.raises(SystemExit) as exit_info:
        main([*EVAL, "--ray"])
    assert exit_info.value.code == 2 and "--ray needs Ray" in capsys.readouterr().err


DYING_ENV = '''
import os
from pathlib import Path

import gymnasium as gym

from dfgym.envs.core import DangerFieldEnv


class DieOnce(DangerFieldEnv):
    """PlanarReach whose first reset kills its process (a worker that dies), later ones run."""

    def reset(self, **kwargs):
        mark = Path(os.environ["DFGYM_TEST_MARK"])
        if not mark.exists():
            mark.write_text("died")
            os._exit(1)
        return super().reset(**kwargs)


gym.register("DieOnce-v0", entry_point="dying_env:DieOnce", max_episode_steps=50,
             kwargs=dict(robot="planar2dof", cell="posts", task="reach_point"))
'''


def test_an_episode_whose_worker_dies_is_retried(tmp_path, monkeypatch):
    (tmp_path / "dying_env.py").write_text(DYING_ENV)
    mark = tmp_path / "mark"
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.setenv("DFGYM_TEST_MARK", str(mark))
    out = in_private_network("""
        from dfgym.evaluation import EpisodeTask, run
        from dfgym.policy_specs import PolicySpec
        tasks = [EpisodeTask("dying_env:DieOnce-v0", PolicySpec("pd"), seed, 20) for seed in (0, 1)]
        results = run(tasks, jobs=2, progress=False, ray_address="local")
        print("seeds", [r.seed for r in results], "steps", [len(r.series["danger_field"]) for r in results])
        """, tmp_path)
    assert mark.read_text() == "died"  # a worker did die ...
    assert "seeds [0, 1] steps [20, 20]" in out  # ... and both episodes completed
