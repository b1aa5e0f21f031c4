"""Time dfgym.danger_field against baselines measured in the same run.

    python scripts/bench_danger_field.py [--repeat 7] [--no-compile]

Single call on the IRB-140's real geometry (5 segments x 6 human points x 6 joints, value
and both gradients; inputs as the env has them: RobotModel.kinematics results and the
human points of IRB140Cycle-v1 under the passivity controller while the human works beside
the robot), through ``danger_field`` and through ``field_into``. Baselines: one raw
``p.stepSimulation`` of the IRB-140 world after reset (the robot at home, the human away: the
cheapest step, target at most 1.0 x) and at the same states as the danger-field inputs (median
over them of the first 20 steps from each restored state and its joint references). The
ratios to the step after reset are medians over rounds that time 2000 such steps and then the
calls back to back (this machine's slow and fast spells last minutes: a baseline timed once
can fall in another).
Batched: planar-arm configurations per second (2 segments x 6 points; target 100,000/s on one
core), with 1 and 2 numba threads. The NumPy implementation this kernel replaced (read from
git, commit ``OLD_COMMIT``) is timed too when the script runs in a checkout. Compile time:
import and first calls in a fresh process with an empty ``NUMBA_CACHE_DIR`` (cold) and again
with that cache (warm).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import types
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np
import pybullet as p
from _timing import Snapshot, median_seconds, paired_seconds

import dfgym  # noqa: F401  (registers the envs)
from dfgym.danger_field import danger_field, field_into
from dfgym.models import load_robot
from dfgym.policies.passivity import PassivityController

OLD_COMMIT = "84a9ee6"
"""The last commit with the pure-NumPy danger field."""

_FIRST_CALLS = """
import time
start = time.perf_counter()
import numpy as np
from dfgym.danger_field import DangerFieldParams, danger_field
rng = np.random.default_rng(0)
args = rng.normal(size=(2, 3)), rng.normal(size=(2, 3)), rng.normal(size=(2, 3, 2)), rng.normal(size=(2, 3, 2)), rng.normal(size=2)
danger_field(DangerFieldParams(0.1), *args, rng.normal(size=(3, 3)))
danger_field(DangerFieldParams(0.1), *(np.stack([x, x]) for x in args), rng.normal(size=(3, 3)))
print(time.perf_counter() - start)
"""


def old_implementation():
    """The NumPy ``danger_field`` of OLD_COMMIT, or None outside a git checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        source = subprocess.run(
            ["git", "-C", str(root), "show", f"{OLD_COMMIT}:dfgym/danger_field.py"],
            capture_output=True, text=True, check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    module = sys.modules["danger_field_numpy"] = types.ModuleType("danger_field_numpy")
    exec(compile(source, "danger_field_numpy.py", "exec"), module.__dict__)
    return module


def irb140_inputs(n_samples: int = 20):
    """The IRB-140 world (open), a function running 2000 raw steps from the state just after
    reset, the step time (s) at the sample states, and (params, kinematics, qd, points) while
    the human is near."""
    env = gym.make("dfgym/IRB140Cycle-v1", human_script="walk_in_and_leave").unwrapped
    obs, _ = env.reset(seed=0)
    client = env.world.id
    after_reset = Snapshot(env)

    def steps_after_reset() -> None:
        after_reset.restore()
        for _ in range(2000):
            p.stepSimulation(physicsClientId=client)

    policy = PassivityController.from_env(env)
    samples, states = [], []
    for k in range(8500):  # the human walks in at about 7 s and works beside the table
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if k >= 1750 and k % 300 == 0 and len(samples) < n_samples:
            samples.append((env.robot_model.kinematics(obs["q"]), obs["qd"].copy(), obs["points"].copy()))
            states.append(Snapshot(env))
        if terminated or truncated:
            break
    at_samples = []
    for state in states:
        at_samples.append(median_seconds(lambda: (state.restore(), p.stepSimulation(physicsClientId=client)), 20, 7))
    restore_time = median_seconds(states[0].restore, 20, 7)
    return env, steps_after_reset, float(np.median(at_samples)) - restore_time, env.danger_field_params, samples


def compile_seconds() -> tuple[float, float]:
    """Import and first calls in a fresh process with an empty numba cache, then with that cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}

        def run() -> float:
            done = subprocess.run([sys.executable, "-c", _FIRST_CALLS], env=env, capture_output=True, text=True, check=True)
            return float(done.stdout)

        return run(), run()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timings, paired rounds for the ratios to the step after reset (medians shown)")
    parser.add_argument("--no-compile", action="store_true", help="skip the compile-time subprocesses")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    old = old_implementation()

    env, steps_after_reset, step_near, params, samples = irb140_inputs()
    m, n = len(samples[0][2]), len(samples[0][1])
    outputs = np.empty(m), np.empty(m), np.empty((m, n)), np.empty((m, n))
    prepared = [[np.ascontiguousarray(x, dtype=np.float64) for x in (k.a, k.b, k.ja, k.jb, qd, pts)] for k, qd, pts in samples]

    def versus_step(call, inputs) -> tuple[float, float, float]:
        """Seconds per call (100 passes over ``inputs``) and per raw step after reset, in rounds
        that time 2000 such steps and then the calls back to back; and the rounds' median ratio."""
        rounds = paired_seconds(lambda: [call(*x) for _ in range(100) for x in inputs], steps_after_reset, args.repeat)
        calls = 100 * len(inputs)
        return (statistics.median(s for s, _ in rounds) / calls, statistics.median(b for _, b in rounds) / 2000,
                statistics.median(s / calls / (b / 2000) for s, b in rounds))

    single, step, single_ratio = versus_step(lambda k, qd, pts: danger_field(params, k.a, k.b, k.ja, k.jb, qd, pts), samples)
    low_level, _, low_level_ratio = versus_step(lambda *x: field_into(params, *x, *outputs), prepared)

    env.close()
    planar = load_robot("planar2dof")
    n_configs = 20000
    qs = rng.uniform(planar.q_lower, planar.q_upper, size=(n_configs, 2))
    kin = [planar.kinematics(q) for q in qs]
    ab = [np.stack([getattr(k, name) for k in kin]) for name in ("a", "b", "ja", "jb")]
    qds = rng.normal(size=(n_configs, 2))
    obstacles = rng.uniform(-2, 2, size=(6, 3)) * [1, 1, 0]
    rates = {}
    threads = numba.get_num_threads()
    for count in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        numba.set_num_threads(count)
        rates[count] = n_configs / median_seconds(lambda: danger_field(params, *ab, qds, obstacles), 1, args.repeat)
    numba.set_num_threads(threads)

    print(f"danger_field, medians of {args.repeat} timings (the ratios to the step after reset: of rounds paired with it)")
    print(f"IRB-140, 5 segments x 6 human points x 6 joints, {len(samples)} configurations with the human near (eps {params.eps:g}):")
    print(f"  baseline, one p.stepSimulation of the IRB-140 world: {step * 1e6:8.1f} us after reset, {step_near * 1e6:.1f} us at the same states")
    print(f"  danger_field (Pinocchio's arrays):                   {single * 1e6:8.1f} us   {single_ratio:5.2f} x the step after reset (target <= 1.0), {single / step_near:.2f} x at the same states")
    print(f"  field_into (prepared arrays, preallocated outputs):  {low_level * 1e6:8.1f} us   {low_level_ratio:5.2f} x the step after reset, {low_level / step_near:.2f} x at the same states")
    if old is not None:
        old_params = old.DangerFieldParams(params.eps, params.lambda1, params.lambda2, params.lambda3)
        numpy_single = median_seconds(lambda: [old.danger_field(old_params, k.a, k.b, k.ja, k.jb, qd, pts) for k, qd, pts in samples],
                                      100, args.repeat) / len(samples)
        print(f"  NumPy implementation of {OLD_COMMIT}:                  {numpy_single * 1e6:8.1f} us   {numpy_single / step:5.2f} x the step ({numpy_single / single:.1f} x danger_field)")
    print("batched, planar arm, 2 segments x 6 points (target 100,000/s on one core):")
    for count, rate in rates.items():
        print(f"  {count} thread{'s' if count > 1 else ' '}:                                          {rate:8.0f} configurations/s   {rate / 1e5:5.2f} x the target")
    if old is not None:
        numpy_rate = n_configs / median_seconds(lambda: old.danger_field(old_params, *ab, qds, obstacles), 1, 3)
        print(f"  NumPy implementation of {OLD_COMMIT}:                  {numpy_rate:8.0f} configurations/s")
    if not args.no_compile:
        cold, warm = compile_seconds()
        print(f"import and first single + batched calls in a fresh process: {cold:.1f} s with an empty numba cache, {warm:.1f} s from the cache")


if __name__ == "__main__":
    main()
