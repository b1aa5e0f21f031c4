"""Ray against the local executor: the same sweep's episodes as Ray tasks and in ``--jobs`` processes.

    python scripts/bench_ray.py [--rounds 2] [--jobs 2] [--episodes 10] [--max-steps N]

The sweep of docs/evaluation.md (PlanarRandom-v1, passivity, eps = 0.05, 0.1, 0.2 x alpha = 1,
5, 25, seeds 0..episodes-1: 9 points x 10 seeds by default) through ``dfgym.evaluation.run``,
once with ``jobs`` local processes and once on a local Ray instance of ``jobs`` CPUs, for
``--rounds`` rounds, the executor that runs first alternating (ABBA: the machine's load drifts).
The local executor's time includes starting and stopping its processes; Ray's ``ray.init`` is
timed apart and not counted, nor its shutdown (its workers, like the local processes, import
dfgym within the counted time). Prints each round's times, the CPU time the workers' main
threads spent in the episodes, the ratio (the local executor's time over Ray's: Ray's
throughput relative to ``--jobs``; target of the scale-out issue >= 0.9), the ratio of the summed
times over all rounds and the median of the rounds' ratios; and checks that both gave the same
(deterministic) metrics (exit status 1 if not). Needs ``pip install 'dfgym[ray]'``. Ray opens
network ports: run it in a private network namespace (README, Benchmarks), and from outside a
checkout, since Ray's workers put the driver's working directory on their ``sys.path`` and may
import a checkout's dfgym instead of the installed one.
"""

from __future__ import annotations

import argparse
import statistics
import time

import dfgym  # noqa: F401  (registers the envs)
from dfgym import evaluation, sweep
from dfgym.policy_specs import parse_policy
from dfgym.report import episode_row

ENV_ID = "dfgym/PlanarRandom-v1"
AXES = ("eps=0.05,0.1,0.2", "alpha=1,5,25")


def sweep_tasks(episodes: int, max_steps: int | None) -> list[evaluation.EpisodeTask]:
    spec = parse_policy("passivity")
    values = sweep.points([sweep.parse_axis(text) for text in AXES])
    env_side = sweep.env_keys(ENV_ID, values[0])
    routed = [sweep.route(ENV_ID, spec, point, env_side) for point in values]
    return sweep.tasks(ENV_ID, spec, routed, list(range(episodes)), max_steps)


def timed_episode(task: evaluation.EpisodeTask) -> tuple[evaluation.EpisodeResult, float]:
    """One episode and the CPU seconds its worker's main thread spent on it."""
    start = time.thread_time()
    result = evaluation.run_episode(task)
    return result, time.thread_time() - start


def timed_local(tasks, jobs: int) -> tuple[float, list]:
    start = time.perf_counter()
    results = evaluation.run(tasks, jobs=jobs, progress=False, episode=timed_episode)
    return time.perf_counter() - start, results


def timed_ray(tasks, jobs: int) -> tuple[float, float, list]:
    """Start-up seconds, episode seconds and results on a local Ray instance of ``jobs`` CPUs."""
    start = time.perf_counter()
    with evaluation.ray_session("local", jobs):  # run() uses the open session
        started = time.perf_counter()
        results = evaluation.run(tasks, jobs=jobs, progress=False, ray_address="local", episode=timed_episode)
        done = time.perf_counter()
    return started - start, done - started, results


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2, help="rounds of one run each way (>= 1)")
    parser.add_argument("--jobs", type=int, default=2, help="local processes, and Ray's CPUs (>= 2)")
    parser.add_argument("--episodes", type=int, default=10, help="seeds per sweep point")
    parser.add_argument("--max-steps", type=int, default=None, help="cap each episode (default: the env's limit)")
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error(f"--rounds must be >= 1, got {args.rounds}")
    if args.jobs < 2:  # --jobs 1 runs the episodes in this process, not in a worker
        parser.error(f"--jobs must be >= 2, got {args.jobs}")
    try:
        import ray  # noqa: F401
    except ImportError:
        parser.error("Ray is not installed: pip install 'dfgym[ray]'")
    tasks = sweep_tasks(args.episodes, args.max_steps)
    print(f"{len(tasks)} episodes ({ENV_ID}, passivity, {' x '.join(AXES)}), {args.jobs} jobs / Ray CPUs")
    if args.rounds % 2:
        print(f"note: {args.rounds} rounds is not balanced (--jobs runs first in one round more than Ray)")
    local_times, ray_times, all_same = [], [], True
    for r in range(args.rounds):
        # ABBA: the executor that runs first alternates, so that a drift of the machine's speed
        # over the rounds favours neither
        if r % 2 == 0:
            local, local_results = timed_local(tasks, args.jobs)
            startup, ray_time, ray_results = timed_ray(tasks, args.jobs)
        else:
            startup, ray_time, ray_results = timed_ray(tasks, args.jobs)
            local, local_results = timed_local(tasks, args.jobs)
        same = [episode_row(a) for a, _ in local_results] == [episode_row(b) for b, _ in ray_results]
        all_same &= same
        local_times.append(local)
        ray_times.append(ray_time)
        local_cpu, ray_cpu = (sum(cpu for _, cpu in results) for results in (local_results, ray_results))
        first = "--jobs first" if r % 2 == 0 else "Ray first"
        print(f"round {r + 1} ({first}): --jobs {args.jobs} {local:6.1f} s, Ray {ray_time:6.1f} s "
              f"(+ {startup:.1f} s of ray.init, not counted): {local / ray_time:.2f}x; episodes' CPU (workers' main "
              f"threads) {local_cpu:.1f} s against {ray_cpu:.1f} s; same metrics: {same}")
    ratios = [a / b for a, b in zip(local_times, ray_times)]
    print(f"Ray at {sum(local_times) / sum(ray_times):.2f}x the throughput of --jobs {args.jobs} over all rounds "
          f"(summed times; median of the rounds' ratios {statistics.median(ratios):.2f}x; target >= 0.9x)")
    return 0 if all_same else 1


if __name__ == "__main__":
    raise SystemExit(main())
