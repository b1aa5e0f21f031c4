"""The compiled kernels: a fixed set of signatures, the on-disk cache, a read-only install."""

from __future__ import annotations

import importlib
import os
import pkgutil
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import dfgym
from dfgym.policies import make_policy

# One episode piece of every env under each built-in controller, and the batched field.
_WORKLOAD = "import dfgym\nfrom dfgym._warmup import run_every_kernel\nrun_every_kernel(5)\n"


def _dispatchers() -> dict[str, CPUDispatcher]:
    """Every numba function of the dfgym package, by qualified name."""
    found = {}
    for info in pkgutil.walk_packages(dfgym.__path__, "dfgym."):
        if info.name.startswith(("dfgym.assets", "dfgym.baselines")):
            continue
        module = importlib.import_module(info.name)
        for name, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == info.name:
                found[f"{info.name}.{name}"] = value
    return found


def test_kernels_compile_a_fixed_small_set_of_signatures():
    """After the envs, the controllers and the batched field ran, running them again on
    observations of other layouts (read-only, non-contiguous, float32, lists) compiles nothing
    new, and no kernel has more than a few signatures (internal helpers get one per caller)."""
    exec(compile(_WORKLOAD, "<workload>", "exec"), {})
    dispatchers = _dispatchers()
    before = {name: len(d.signatures) for name, d in dispatchers.items()}
    assert any(before.values()), "the workload ran no kernel"
    for env_id in dfgym.ENV_IDS:
        env = gym.make(env_id)
        obs, _ = env.reset(seed=1)
        for name in ("passivity", "firas", "pd"):
            policy = make_policy(name, env)
            for variant in (_read_only, _strided, _float32, _lists):
                action = policy.predict(variant(obs))[0]
                policy.storage(variant(obs))
                obs = env.step(variant({"a": action})["a"])[0]
        env.close()
    env = gym.make("dfgym/IRB140Cycle-v1")  # random actions: contacts on the wrist sensor and the links
    env.reset(seed=0)
    rng, sensed, touched = np.random.default_rng(0), 0, 0
    for _ in range(600):
        obs = env.step(rng.uniform(-1.0, 1.0, 6).astype(np.float32))[0]
        sensed += bool(obs["wrench"].any())
        touched += bool(env.unwrapped.arm.contact_torque(obs["q"]).any())
    assert sensed and touched, (sensed, touched)
    env.close()
    grown = {name: d.signatures for name, d in dispatchers.items() if len(d.signatures) > before[name]}
    assert not grown, grown
    for name, d in dispatchers.items():
        assert len(d.signatures) <= 4, (name, d.signatures)


def _read_only(obs):
    out = {k: np.array(v) for k, v in obs.items()}
    for v in out.values():
        v.flags.writeable = False
    return out


def _strided(obs):
    return {k: np.repeat(np.asarray(v)[..., None], 2, axis=-1)[..., 0] for k, v in obs.items()}


def _float32(obs):
    return {k: np.asarray(v, dtype=np.float32) for k, v in obs.items()}


def _lists(obs):
    return {k: np.asarray(v).tolist() for k, v in obs.items()}


def _run(code: str, env: dict[str, str], cwd: Path, wrap: list[str] | None = None) -> str:
    command = [*(wrap or []), sys.executable, "-c", code]
    result = subprocess.run(command, env=env, cwd=cwd, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout


_CACHE_STATS = _WORKLOAD + textwrap.dedent(
    """
    import importlib, pkgutil
    from numba.core.registry import CPUDispatcher
    misses = hits = 0
    for info in pkgutil.walk_packages(dfgym.__path__, "dfgym."):
        if info.name.startswith(("dfgym.assets", "dfgym.baselines")):
            continue
        for value in vars(importlib.import_module(info.name)).values():
            if isinstance(value, CPUDispatcher) and value.signatures:
                misses += sum(value.stats.cache_misses.values())
                hits += sum(value.stats.cache_hits.values())
    import dfgym._jit
    print(hits, misses, dfgym._jit.cache_dir())
    """
)


def test_a_new_process_loads_the_cache_instead_of_compiling(tmp_path):
    """Two fresh processes with an empty cache folder: the first compiles, the second (as a
    spawned `dfgym eval --jobs` worker or SubprocVecEnv would) only loads."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    hits, misses, _ = _run(_CACHE_STATS, env, tmp_path).split()
    assert int(misses) > 0 and int(hits) == 0
    hits, misses, _ = _run(_CACHE_STATS, env, tmp_path).split()
    assert int(misses) == 0 and int(hits) > 0


def _installed_copy(root: Path) -> Path:
    """A copy of the package laid out as a wheel installs it (assets and baselines inside)."""
    source = Path(dfgym.__file__).parent
    target = root / "site" / "dfgym"
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(source, target, ignore=ignore)
    for sub in ("assets", "baselines"):
        package = importlib.import_module(f"dfgym.{sub}")
        if not (target / sub).exists():
            shutil.copytree(Path(package.__file__).parent, target / sub, ignore=ignore)
    return target.parent


@pytest.mark.skipif(shutil.which("unshare") is None or os.geteuid() != 0,
                    reason="needs unshare and root for read-only bind mounts")
def test_read_only_install_and_home(tmp_path):
    """With the package folder and HOME mounted read-only and no NUMBA_CACHE_DIR, the envs
    still run and numba caches in the temp folder dfgym chooses."""
    site = _installed_copy(tmp_path)
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME=str(home), PYTHONPATH=str(site), TMPDIR=str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    code = _CACHE_STATS
    mounts = f"mount --bind -o ro {site} {site} && mount --bind -o ro {home} {home}"
    wrap = ["unshare", "-m", "sh", "-c", f'{mounts} && exec "$0" "$@"']
    for expect_hits in (False, True):
        hits, misses, cache = _run(code, env, tmp_path, wrap).split()
        assert cache.startswith(str(tmp_path / "tmp")), cache
        assert (int(hits) > 0) == expect_hits and (int(misses) > 0) != expect_hits
    assert any(Path(cache).rglob("*.nbi"))
    assert not any(site.rglob("*.nbi")) and not any(home.rglob("*"))


def test_pickled_env_runs_the_kernels():
    """Nothing compiled lives on an env: a pickled copy steps to the same observation."""
    import pickle

    env = gym.make("dfgym/IRB140Cycle-v1")
    copy = pickle.loads(pickle.dumps(env))
    policy = make_policy("passivity", env)
    obs_a, _ = env.reset(seed=0)
    obs_b, _ = copy.reset(seed=0)
    for _ in range(20):
        obs_a = env.step(policy.predict(obs_a)[0])[0]
        obs_b = copy.step(policy.predict(obs_b)[0])[0]
    for key in obs_a:
        np.testing.assert_array_equal(obs_a[key], obs_b[key])
    env.close()
    copy.close()
