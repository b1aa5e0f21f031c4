"""SB3 PPO training fps on PlanarReach-v1 and IRB140Reach-v1, against panda-gym's PandaReach-v3.

    python scripts/bench_training.py [--steps 4096] [--repeat 3]

The same PPO set-up everywhere (MlpPolicy 64x64, n_steps 1024 per env, batch 256, 10 epochs,
one torch thread, CPU), 1 env and 2 SubprocVecEnv. dfgym envs run in the training wrappers of
``dfgym train`` at a 40 ms decision period (``DecisionPeriod(env, 10)``), the control rate of
PandaReach-v3 (25 Hz, 20 physics substeps). fps = agent steps per wall second of
``model.learn`` (rollouts and updates). Each of ``--repeat`` rounds trains on PandaReach-v3
and then on every env back to back (seed = the round's index); fps and ratios are medians over
the rounds (this machine's slow and fast spells last minutes). Targets (issue
12): PlanarReach-v1 >= 1.5x and IRB140Reach-v1 >= 1.0x PandaReach-v3's with as many envs,
measured in the same run. panda-gym is a
benchmark-only dependency (``pip install panda-gym``); without it only the dfgym figures print.

Two more rows bound what any env can reach: ``no-op env``, the same PPO on an env whose step
does nothing (PlanarReach-v1's agent spaces; SB3's own cost per step), and, per dfgym env, its
``env only`` time per decision (random actions, no learning) with the time of one danger-field
call on the last state reached (its cost varies with the configuration). Agents see what their shipped PPO
recipe gives them (the goal offset on PlanarReach-v1).
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

import dfgym  # noqa: F401  (registers the envs)
from dfgym.danger_field import danger_field
from dfgym.training import load_recipe, make_agent_env

PPO_SETUP = dict(n_steps=1024, batch_size=256, n_epochs=10, policy_kwargs={"net_arch": [64, 64]})
DECISION_PERIOD = 10  # 40 ms, PandaReach-v3's control period
TARGETS = {"dfgym/PlanarReach-v1": 1.5, "dfgym/IRB140Reach-v1": 1.0}
"""fps ratio to PandaReach-v3's (issue 12)."""


def panda_env() -> gym.Env:
    import panda_gym  # noqa: F401  (registers PandaReach-v3)

    return gym.wrappers.FlattenObservation(gym.make("PandaReach-v3"))


def agent_env(env_id: str) -> gym.Env:
    """``env_id`` in the wrappers of ``dfgym train``, with its PPO recipe's goal offset."""
    return make_agent_env(env_id, DECISION_PERIOD, goal_offset=load_recipe(env_id, "ppo").goal_offset)


class NoOpEnv(gym.Env):
    """PlanarReach-v1's agent observation and action spaces; a step costs nothing; 1,500 steps."""

    def __init__(self) -> None:
        template = agent_env("dfgym/PlanarReach-v1")
        self.observation_space, self.action_space = template.observation_space, template.action_space
        template.close()
        self._obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        self._t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._t = 0
        return self._obs, {}

    def step(self, action):
        self._t += 1
        return self._obs, 0.0, False, self._t >= 1500, {}


def decision_time(env_id: str, decisions: int = 500) -> tuple[float, float]:
    """Seconds per agent decision of ``env_id`` in the training wrappers (random actions), and
    seconds of one danger-field call on its last state (one per control step)."""
    env = agent_env(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(decisions):
        if any(env.step(env.action_space.sample())[2:4]):
            env.reset()
    elapsed = (time.perf_counter() - start) / decisions
    base = env.unwrapped
    q, qd = base.arm.state()
    kin, points = base.robot_model.kinematics(q), base._points[0]
    start = time.perf_counter()
    for _ in range(decisions):
        danger_field(base.danger_field_params, kin.a, kin.b, kin.ja, kin.jb, qd, points)
    field = (time.perf_counter() - start) / decisions
    env.close()
    return elapsed, field


def fps(make_env, n_envs: int, steps: int, seed: int) -> float:
    """fps of one PPO training of ``steps`` steps on ``n_envs`` envs."""
    vec_env = make_vec_env(make_env, n_envs=n_envs, seed=seed,
                           vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv,
                           vec_env_kwargs={"start_method": "spawn"} if n_envs > 1 else None)
    try:
        model = PPO("MlpPolicy", vec_env, seed=seed, device="cpu", verbose=0, **PPO_SETUP)
        model.set_logger(Logger(None, []))  # SB3's default logger leaves an empty SB3-* folder in /tmp
        start = time.perf_counter()
        model.learn(total_timesteps=steps)
        return model.num_timesteps / (time.perf_counter() - start)
    finally:
        vec_env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4096, help="agent steps per training run")
    parser.add_argument("--repeat", type=int, default=3, help="rounds of training runs, one per env (medians shown)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    try:
        import panda_gym  # noqa: F401
        have_panda = True
    except ImportError:
        have_panda = False
        print("panda-gym is not installed (pip install panda-gym): no PandaReach-v3 baseline")
    envs = {"no-op env": NoOpEnv, **{env_id: functools.partial(agent_env, env_id) for env_id in TARGETS}}
    for n_envs in (1, 2):
        rounds = []  # one training of PandaReach-v3 and then of each env, back to back, per seed
        for seed in range(args.repeat):
            rates = {"PandaReach-v3": fps(panda_env, n_envs, args.steps, seed)} if have_panda else {}
            rates.update({name: fps(make_env, n_envs, args.steps, seed) for name, make_env in envs.items()})
            rounds.append(rates)
        median = {name: statistics.median(r[name] for r in rounds) for name in rounds[0]}
        versus = {name: statistics.median(r[name] / r["PandaReach-v3"] for r in rounds) if have_panda else None
                  for name in envs}
        if have_panda:
            print(f"PandaReach-v3          {n_envs} env(s): {median['PandaReach-v3']:7.0f} fps")
        for name in envs:
            if versus[name] is None:
                ratio = ""
            elif name in TARGETS:
                ratio = f"   {versus[name]:.2f}x PandaReach-v3 (target {TARGETS[name]}x)"
            else:
                ratio = f"   {versus[name]:.2f}x PandaReach-v3: the ceiling of any env"
            print(f"{name.split('/')[-1]:22s} {n_envs} env(s): {median[name]:7.0f} fps{ratio}")
        if have_panda and n_envs == 1:
            budget = 1.0 / (1.5 * median["PandaReach-v3"]) - 1.0 / median["no-op env"]  # one process: SB3's time plus the env's
            print(f"time per decision left to an env at 1.5x PandaReach-v3 (1 env): {budget * 1e6:.0f} us")
    for env_id in ("dfgym/PlanarReach-v1", "dfgym/IRB140Reach-v1"):
        decision, field = decision_time(env_id)
        print(f"{env_id.split('/')[-1]:22s} env only: {decision * 1e6:7.0f} us per decision ({DECISION_PERIOD} "
              f"control steps of {decision / DECISION_PERIOD * 1e6:.0f} us; the danger field {field * 1e6:.0f} us of each)")


if __name__ == "__main__":
    main()
