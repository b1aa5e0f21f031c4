"""Soak test (by hand, not in CI): long runs and numerical stress, printing figures.

    python scripts/soak.py [--random-steps 1000000] [--policy-steps 100000] [--every 50000]

1. ``IRB140Cycle-v1`` under seeded random actions, then under the passivity controller: steps/s
   over time and resident memory (RSS); fails on any NaN/inf in an observation or reward, and
   reports the RSS growth after warm-up (target: under 5 MB).
2. Numerical stress of the danger field: points on a segment, at its ends, 1e-9 m and 1e6 m
   away, zero and huge velocities: all results finite, and SDF_e <= 1/eps respected.
"""

from __future__ import annotations

import argparse
import resource
import time

import gymnasium as gym
import numpy as np

import dfgym  # noqa: F401  (registers the ids)
from dfgym.danger_field import DangerFieldParams, danger_field
from dfgym.policies import make_policy

WARM_UP = 20000


def rss_mb() -> float:
    """Resident set size now (MB), from /proc (getrusage only gives the peak)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def soak(env_id: str, steps: int, every: int, policy: str | None) -> None:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    agent = make_policy(policy, env) if policy else None
    rng = np.random.default_rng(0)
    label = policy or "random actions"
    print(f"{env_id}, {label}, {steps} steps")
    start = last = time.perf_counter()
    base_rss = None
    for step in range(1, steps + 1):
        action = agent.predict(obs)[0] if agent else rng.uniform(-1, 1, env.action_space.shape)
        obs, reward, terminated, truncated, _ = env.step(action)
        if not (np.isfinite(reward) and all(np.isfinite(v).all() for v in obs.values())):
            raise RuntimeError(f"non-finite observation or reward at step {step}")
        if terminated or truncated:
            obs, _ = env.reset(seed=step)
        if step == WARM_UP:
            base_rss = rss_mb()
        if step % every == 0:
            now = time.perf_counter()
            growth = "" if base_rss is None else f"  growth since warm-up {rss_mb() - base_rss:+.2f} MB"
            print(f"  {step:8d} steps  {every / (now - last):7.0f} steps/s  RSS {rss_mb():7.1f} MB{growth}")
            last = now
    env.close()
    print(f"  done: {steps / (time.perf_counter() - start):.0f} steps/s overall, no NaN, no exception")


def stress_danger_field() -> None:
    print("danger field stress")
    params = DangerFieldParams(eps=1e-3)
    a, b = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    jac = np.random.default_rng(0).normal(size=(1, 3, 3))
    points = np.array([[0.5, 0, 0], [0, 0, 0], [1, 0, 0], [0.5, 1e-9, 0], [1 + 1e-9, 0, 0], [1e6, 0, 0], [0, 1e6, 1e6]])
    worst = 0.0
    for qd in (np.zeros(3), np.ones(3), np.full(3, 1e6), np.array([1e-12, 0, 0])):
        res = danger_field(params, a, b, jac, jac, qd, points)
        for name in ("sdf", "ddf", "grad_sdf", "ddf_dqd"):
            if not np.isfinite(getattr(res, name)).all():
                raise RuntimeError(f"{name} not finite for qd = {qd}")
        worst = max(worst, res.sdf.max() * params.eps)
        print(f"  |qd| = {np.linalg.norm(qd):8.1e}: finite; max SDF = {res.sdf.max():.6g} (1/eps = {1 / params.eps:g}); "
              f"max DDF = {res.ddf.max():.3g}")
    if worst > 1.0 + 1e-12:
        raise RuntimeError(f"SDF above 1/eps: {worst}")
    print("  SDF <= 1/eps everywhere")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random-steps", type=int, default=1_000_000)
    parser.add_argument("--policy-steps", type=int, default=100_000)
    parser.add_argument("--every", type=int, default=50_000, help="print every this many steps")
    args = parser.parse_args()
    stress_danger_field()
    soak("dfgym/IRB140Cycle-v1", args.random_steps, args.every, None)
    soak("dfgym/IRB140Cycle-v1", args.policy_steps, args.every, "passivity")


if __name__ == "__main__":
    main()
