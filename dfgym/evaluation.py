"""Run evaluation episodes (env id x policy x seed), in parallel processes, and aggregate them.

Every episode is a pure function of (env id, policy, seed, max_steps): the env is made fresh
and reset with the seed, the random policy draws from the same seed, and results come back
in task order whatever the number of jobs, so the metrics are bit-identical across runs and
job counts. Only the controller compute times (``metrics.TIMING_NAMES``) vary.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import logging
import multiprocessing
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from dfgym._checks import integer
from dfgym.metrics import METRIC_NAMES, TIMING_NAMES, Interval, episode_metrics, mean_interval
from dfgym.policy_specs import PolicySpec, make_agent
from dfgym.recorder import EpisodeRecorder
from dfgym.video import EpisodeVideo


@dataclass(frozen=True)
class EpisodeTask:
    """One episode to run. max_steps caps its length (None: the env's own time limit)."""

    env_id: str
    policy: PolicySpec
    seed: int
    max_steps: int | None = None
    video_dir: str | None = None
    env_kwargs: tuple[tuple[str, object], ...] = ()
    """Keyword arguments of ``gym.make`` (``dfgym eval --env-kwargs``)."""


@dataclass
class EpisodeResult:
    """Metrics of one episode, its danger-field and distance series (for plots), and its video."""

    env_id: str
    policy: str
    seed: int
    metrics: dict[str, float]
    series: dict[str, np.ndarray] = field(repr=False)
    video: str | None = None


STORAGE_GAINS = ("gamma", "k_d", "k_p", "k_o", "zeta")
"""The controller defaults that V of eq 10 needs (gamma, U's k_p, k_o, zeta, and k_d, which a
controller is built with)."""


def storage_function(env):
    """V of eq 10 with the robot spec's controller defaults, the same for every policy; None
    (V not recorded) for a robot whose spec gives none of them."""
    from dfgym.policies import Policy

    if not set(STORAGE_GAINS) <= set(env.unwrapped.contract.robot.controller):
        return None
    return functools.partial(Policy.from_env(env).storage, check=False)  # the env's own observations


def episode_env(task: EpisodeTask):
    """The env of ``task`` (rendering if it records a video) and its policy; an SB3 policy runs
    on one torch thread (one per worker process; also keeps it reproducible)."""
    if task.policy.path is not None:
        import torch

        torch.set_num_threads(1)
    env = gym.make(task.env_id, render_mode="rgb_array" if task.video_dir else None, **dict(task.env_kwargs))
    try:
        return env, make_agent(task.policy, env, task.seed)
    except BaseException:
        env.close()
        raise


def run_episode(task: EpisodeTask) -> EpisodeResult:
    """Run one episode and compute its metrics."""
    env, agent = episode_env(task)
    try:
        recorder = EpisodeRecorder(env, storage_function(env))
        obs, info = env.reset(seed=task.seed)
        recorder.reset(obs, info)
        video = EpisodeVideo(env, info) if task.video_dir else None
        steps, done = 0, False
        while not done and (task.max_steps is None or steps < task.max_steps):
            start = time.perf_counter()
            action, _ = agent.predict(obs, deterministic=True)
            elapsed = time.perf_counter() - start
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
            done = terminated or truncated
            recorder.step(obs, info, elapsed)
            if video is not None:
                video.step(steps, info)
        record = recorder.record()
        video_path = None if video is None else str(video.write(Path(task.video_dir) / video_name(task)))
    finally:
        env.close()
    series = {
        "time": record.dt * np.arange(1, len(record.danger_field) + 1),
        "danger_field": record.danger_field,
        "min_distance": record.min_distance[1:],
    }
    return EpisodeResult(task.env_id, task.policy.label, task.seed, episode_metrics(record), series, video_path)


def video_name(task: EpisodeTask) -> str:
    """The file name (without suffix) of ``task``'s video."""
    return f"{task.env_id.split('/')[-1]}_{task.policy.label.replace(':', '_')}_seed{task.seed}"


def run(tasks: Sequence[EpisodeTask], jobs: int = 1, progress: bool = True, ray_address: str | None = None,
        finished: dict[int, EpisodeResult] | None = None,
        on_result: Callable[[int, EpisodeResult], None] | None = None,
        episode: Callable[[EpisodeTask], object] = run_episode) -> list:
    """Run ``tasks`` (in ``jobs`` processes if > 1, or as Ray tasks with ``ray_address``: see
    :func:`ray_session`); results in task order, the same whichever way they ran.
    ``episode``: what runs one task (default :func:`run_episode`; a module-level function).

    ``finished``: results of some tasks (by index), not run again (a resumed run);
    ``on_result(index, result)`` is called in this process as each episode finishes.
    """
    jobs = integer("jobs", jobs, 1)
    results: list[EpisodeResult | None] = [None] * len(tasks)
    for i, result in (finished or {}).items():
        results[i] = result
    todo = [i for i in range(len(tasks)) if results[i] is None]
    bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc="episodes", unit="ep", disable=not progress)

    def finish(i: int, result: EpisodeResult) -> None:
        results[i] = result
        if on_result is not None:
            on_result(i, result)
        bar.update()

    try:
        if todo and ray_address is not None:
            with ray_session(ray_address, jobs) as ray:
                remote = ray.remote(num_cpus=1, max_retries=RAY_RETRIES)(episode)
                refs = {remote.remote(tasks[i]): i for i in _longest_first(tasks, todo)}
                pending = list(refs)
                while pending:
                    done, pending = ray.wait(pending, num_returns=1)
                    finish(refs[done[0]], ray.get(done[0]))
        elif jobs == 1 or not todo:
            for i in todo:
                finish(i, episode(tasks[i]))
        else:
            context = multiprocessing.get_context("spawn")  # no fork after PyBullet or torch
            with ProcessPoolExecutor(max_workers=int(jobs), mp_context=context) as pool:
                futures = {pool.submit(episode, tasks[i]): i for i in _longest_first(tasks, todo)}
                for future in as_completed(futures):
                    finish(futures[future], future.result())
    finally:
        bar.close()
    return results  # type: ignore[return-value]


RAY_RETRIES = 3
"""Times Ray reruns an episode whose worker died (the episode is a pure function of its task)."""


@contextlib.contextmanager
def ray_session(address: str, cpus: int):
    """The ``ray`` module, connected: ``address`` ``"local"`` starts a local Ray instance of
    ``cpus`` CPUs (shut down on exit), ``"auto"`` or ``host:port`` joins a running cluster; a
    session already open in this process is used as it is."""
    try:
        import ray
    except ImportError:
        raise ValueError("Ray is not installed: pip install 'dfgym[ray]'") from None
    if ray.is_initialized():
        yield ray
        return
    local = address == "local"
    # Ray runs its workers at nice 15 by default: beside any other load they then get a sliver of
    # the CPU (an episode took 20-40 s there against 1-2 s in a --jobs worker). A local instance
    # is ours alone: its workers run at the driver's priority. A cluster keeps its own setting.
    ray.init(address=None if local else address, num_cpus=cpus if local else None, include_dashboard=False,
             log_to_driver=False, logging_level=logging.WARNING,
             _system_config={"worker_niceness": 0} if local else None)
    try:
        yield ray
    finally:
        ray.shutdown()


def _longest_first(tasks: Sequence[EpisodeTask], indices: Sequence[int]) -> list[int]:
    """``indices`` of ``tasks``, longest possible episodes first (stable), so that no long one
    starts last and runs alone on a parallel run."""
    return sorted(indices, key=lambda i: -_step_limit(tasks[i]))


def _step_limit(task: EpisodeTask) -> int:
    """Longest possible length of an episode (steps), to schedule long ones first."""
    env_id = task.env_id
    if ":" in env_id:  # "module:EnvId", as gym.make takes it: the module registers the id
        module, env_id = env_id.split(":", 1)
        importlib.import_module(module)
    limit = gym.spec(env_id).max_episode_steps or 0
    return min(limit, task.max_steps) if task.max_steps is not None else limit


def aggregate(results: Sequence[EpisodeResult]) -> dict[tuple[str, str], dict[str, Interval]]:
    """Mean and 95% interval of every metric over the seeds of each (env, policy), in first-seen order."""
    groups: dict[tuple[str, str], list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault((r.env_id, r.policy), []).append(r)
    return {
        key: {name: mean_interval([r.metrics[name] for r in group]) for name in (*METRIC_NAMES, *TIMING_NAMES)}
        for key, group in groups.items()
    }
