"""The ``dfgym`` command (also ``python -m dfgym``): ``dfgym eval`` runs the benchmark, ``dfgym sweep``
a parameter sweep, ``dfgym rollout`` a Minari dataset (:mod:`dfgym.datasets`) and ``dfgym train``
trains an RL agent (:mod:`dfgym.training`)."""

from __future__ import annotations

import argparse
import importlib.util
import os
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

DEFAULT_EPISODES = 3
"""Seeds 0..2 per (env, policy) when neither --episodes nor --seeds is given."""
DEFAULT_CYCLE_EPISODES = 2
"""Fewer default seeds on the cycle ids, whose episodes are long (up to 60 s), so that the default
benchmark stays short on 2 cores. Episodes are never shortened."""

DEFAULT_BANK_EPISODES = 20
"""More default seeds on the ids that draw a scenario per seed (PlanarRandom-v1): their success
and contact rates are the result."""

EVAL_HELP = """\
Run policies on dfgym envs over seeds and print one table per env (policies as rows).
Without options: every env id x every shipped controller (and random) x seeds 0..{n}
(the cycles, whose episodes are long: seeds 0..1; PlanarRandom-v1, a scenario per seed:
seeds 0..19), plus each
shipped RL agent on the env it was trained on, full-length episodes (up to 60 s each).

Policies: a built-in name, a shipped agent's name, a `dfgym train` output DIR, or
PATH.zip:ALGO for a Stable-Baselines3 file (ALGO: a2c, ppo, sac, td3; agents trained under
FlattenObservation are fed flattened observations). Trained agents act every decision period
of their training (the action is held in between) and are scored on every control step; they
run on the env they were trained on unless both --env and --policy name them.
WARNING: SB3 files are pickles and loading one runs code from it: load only trusted files.

Reproducible: episodes.csv, aggregate.csv and results.json are bit-identical for the same
seeds and options, whatever --jobs; timing.csv (controller compute time) is not.
"""


ROLLOUT_HELP = """\
Roll out one policy on one env over seeds and save the episodes as a Minari dataset
(pip install 'dfgym[data]'): observations, actions, rewards, terminations, truncations and
per-step infos (cost, cost_collision, danger_field, min_distance, storage V of eq 10, ...),
with the env's spec, so that minari.load_dataset(ID).recover_environment() makes the same env.
The same seeds give the same dataset, file for file, whatever --jobs. Example:

  dfgym rollout --env PlanarReach-v1 --policy passivity --episodes 10 --out datasets
  MINARI_DATASETS_PATH=datasets python -c "import minari; print(minari.load_dataset('dfgym/PlanarReach-v1/passivity-v0'))"
"""

STATS_HELP = """\
Aggregate dfgym train runs over their training seeds with rliable: per group (a recipe's runs)
and metric, the mean, the interquartile mean (IQM) and its stratified-bootstrap 95% interval
over the runs' held-out episodes (evaluation.json), and performance profiles. Example:

  dfgym stats --group ppo=runs/ppo-s0,runs/ppo-s1,runs/ppo-s2 --group sac=runs/sac-s0,runs/sac-s1 --out stats
"""

DEFAULT_SWEEP_EPISODES = 5
"""Seeds 0..4 per point when neither --episodes nor --seeds is given."""

SWEEP_HELP = """\
Run one policy on one env at every point of a parameter grid (or of a seeded random sample),
each point over the same seeds, with the executor of dfgym eval (--jobs or --ray). Writes
DIR/sweep.csv (a row per point: its parameters, each metric's mean and 95% interval, whether it
is on the Pareto front), DIR/pareto.png (time to goal, a failed seed counted at its episode's
end, against --safety; the non-dominated points marked) and DIR/episodes.csv (a row per
episode), each episode kept as it finishes (resumable with --resume).

A key the env takes (eps, and its cell's and task's keywords) goes to the env; any other to the
policy (alpha, beta, k_d, influence_distance, ...). Every point is built once before any episode
runs, so a bad key or value fails at once. Example:

  dfgym sweep --env PlanarRandom-v1 --policy passivity --param eps=0.05,0.1,0.2 \\
      --param alpha=1,5,25 --episodes 10 --out sweep-planar
"""


def _list(seeds: Sequence[int]) -> str:
    return ", ".join(map(str, seeds))


def _env_id(name: str, available: Sequence[str]) -> str:
    for candidate in (name, f"dfgym/{name}"):
        if candidate in available:
            return candidate
    raise ValueError(f"--env {name!r}: unknown env id; available: {', '.join(available)}")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dfgym", description="dfgym: danger-field benchmark for safe human-robot cooperation")
    commands = parser.add_subparsers(dest="command", required=True)
    ev = commands.add_parser("eval", help="evaluate policies on envs over seeds",
                             description=EVAL_HELP.format(n=DEFAULT_EPISODES - 1),
                             formatter_class=argparse.RawDescriptionHelpFormatter)
    ev.add_argument("--env", action="append", metavar="ID", help="env id (repeatable; default: every id in dfgym.ENV_IDS)")
    ev.add_argument("--policy", action="append", metavar="P", help="built-in or shipped agent name, train DIR, or PATH.zip:ALGO (repeatable; default: every built-in and shipped agent)")
    _seed_arguments(ev, f"seeds 0..N-1 (default {DEFAULT_EPISODES})")
    _parameter_arguments(ev)
    _executor_arguments(ev)
    ev.add_argument("--out", type=Path, metavar="DIR", help="write CSV, JSON, Markdown table and plots here "
                    "(and each episode as it finishes, in DIR/episodes)")
    ev.add_argument("--resume", action="store_true", help="continue the interrupted run in --out DIR: keep its "
                    "finished episodes, run the others (the same options)")
    ev.add_argument("--video", action="store_true", help="also render the first seed of each (env, policy) to DIR/videos (needs --out)")
    ev.add_argument("--intervals", action="store_true", help="print 95%% intervals in the terminal tables too")
    ev.add_argument("--no-progress", action="store_true", help="no progress bar")
    ev.set_defaults(handler=eval_command, subparser=ev)
    sw = commands.add_parser("sweep", help="run one policy over a grid or sample of env/policy parameters",
                             description=SWEEP_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    sw.add_argument("--env", required=True, metavar="ID", help="env id, e.g. PlanarRandom-v1")
    sw.add_argument("--policy", required=True, metavar="P", help="as for dfgym eval; parameters only for built-in controllers")
    sw.add_argument("--param", action="append", required=True, metavar="KEY=VALUES",
                    help="KEY=V1,V2,... (a grid axis) or KEY=LOW:HIGH[:log] (with --sample); repeatable")
    sw.add_argument("--sample", type=int, metavar="N", help="N points drawn at random instead of the grid")
    sw.add_argument("--sample-seed", type=int, default=0, metavar="S", help="seed of --sample (default 0)")
    _seed_arguments(sw, f"seeds 0..N-1 per point (default {DEFAULT_SWEEP_EPISODES})")
    sw.add_argument("--safety", default="min_distance", metavar="METRIC",
                    help="safety metric of the Pareto front against the time to goal (default min_distance; "
                         "e.g. peak_danger_field, near_speed)")
    _executor_arguments(sw)
    sw.add_argument("--out", type=Path, required=True, metavar="DIR", help="write sweep.csv, episodes.csv and pareto.png here (and each episode as it finishes)")
    sw.add_argument("--resume", action="store_true", help="continue the interrupted sweep in --out DIR")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.set_defaults(handler=sweep_command, subparser=sw)
    ro = commands.add_parser("rollout", help="roll out a policy into a Minari dataset (offline RL)",
                             description=ROLLOUT_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    ro.add_argument("--env", required=True, metavar="ID", help="env id, e.g. PlanarReach-v1")
    ro.add_argument("--policy", default="passivity", metavar="P", help="as for dfgym eval (default passivity)")
    _seed_arguments(ro, f"seeds 0..N-1 (default {DEFAULT_EPISODES})")
    _parameter_arguments(ro)
    _executor_arguments(ro)
    ro.add_argument("--out", type=Path, metavar="DIR", help="Minari datasets root to write into (default: Minari's, "
                    "MINARI_DATASETS_PATH or ~/.minari/datasets)")
    ro.add_argument("--dataset-id", metavar="ID", help="Minari dataset id (default dfgym/<env>/<policy>-v0)")
    ro.add_argument("--video", action="store_true", help="also a video of every episode, in the dataset's videos folder")
    ro.add_argument("--no-progress", action="store_true", help="no progress bar")
    ro.set_defaults(handler=rollout_command, subparser=ro, resume=False)
    st = commands.add_parser("stats", help="IQM and bootstrap intervals over training seeds (rliable)",
                             description=STATS_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    st.add_argument("--group", action="append", required=True, metavar="NAME=DIR[,DIR...]",
                    help="a recipe's dfgym train runs (one per training seed); repeatable")
    st.add_argument("--metric", action="append", metavar="METRIC",
                    help="held-out metric (repeatable; default success and danger_field_integral)")
    st.add_argument("--reps", type=int, default=5000, help="bootstrap resamples (default 5000)")
    st.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    st.add_argument("--out", type=Path, metavar="DIR", help="write stats.csv, profiles.csv and profiles.png here")
    st.set_defaults(handler=stats_command, subparser=st)
    tr = commands.add_parser("train", help="train an SB3 agent (PPO, SAC, PPO-Lagrangian) on a dfgym env",
                             description=_train_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    _train_arguments(tr)
    tr.set_defaults(handler=train_command, subparser=tr)
    return parser


def _seed_arguments(parser: argparse.ArgumentParser, episodes_help: str) -> None:
    """--episodes N or --seeds S ..., shared by eval, sweep and rollout (read by :func:`_seeds`)."""
    seeds = parser.add_mutually_exclusive_group()
    seeds.add_argument("--episodes", type=int, metavar="N", help=episodes_help)
    seeds.add_argument("--seeds", type=int, nargs="+", metavar="S", help="explicit seeds")


def _seeds(args: argparse.Namespace, default_episodes: int) -> list[int]:
    """The seeds --seeds or --episodes ask for (seeds 0..default_episodes-1 if neither)."""
    return args.seeds if args.seeds is not None else list(range(args.episodes or default_episodes))


def _parameter_arguments(parser: argparse.ArgumentParser) -> None:
    """--env-kwargs and --policy-params, shared by eval and rollout."""
    parser.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY=VALUE",
                        help="keyword arguments of every env (VALUE a Python literal, else a string), e.g. eps=0.3")
    parser.add_argument("--policy-params", nargs="+", default=[], metavar="KEY=VALUE",
                        help="parameters of the built-in controllers, e.g. alpha=2.0 k_d=20")


def _executor_arguments(parser: argparse.ArgumentParser) -> None:
    """--jobs, --ray and --max-steps, shared by eval, sweep and rollout."""
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel episode processes (default: CPU count)")
    parser.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                        help="run the episodes as Ray tasks: on a local Ray instance of --jobs CPUs, or with ADDRESS "
                             "(auto or host:port) on a running cluster (pip install 'dfgym[ray]')")
    parser.add_argument("--max-steps", type=int, metavar="N", help="cap every episode at N env steps (default: each env's time limit)")


def _train_help() -> str:
    from dfgym import training

    return training.__doc__.split("\n\n", 1)[1]


def _train_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dfgym train`` and ``baselines/train.py``."""
    from dfgym.training import ALGOS

    parser.add_argument("--algo", required=True, choices=ALGOS, help="SB3 PPO, SAC, or PPO-Lagrangian")
    parser.add_argument("--env", required=True, metavar="ID", help="dfgym env id, e.g. PlanarReach-v1")
    parser.add_argument("--steps", type=int, required=True, help="training decisions (env steps of the agent)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the agent and of the training envs (default 0)")
    parser.add_argument("--n-envs", type=int, default=1, help="parallel envs (SubprocVecEnv if > 1; default 1)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory (must not hold a model)")
    parser.add_argument("--cost-coef", type=float, default=0.0, metavar="C", help="ppo/sac: train on reward - C * cost")
    parser.add_argument("--cost-limit", type=float, metavar="L", help="ppo-lag: episode-cost limit (default: the config's)")
    parser.add_argument("--config", type=Path, metavar="TOML", help="recipe file (default: the shipped config of the env)")
    parser.add_argument("--eval-episodes", type=int, metavar="N", help="held-out evaluation episodes (default: the config's; 0: none)")
    parser.add_argument("--eval-max-steps", type=int, metavar="N", help="cap evaluation episodes at N control steps")
    parser.add_argument("--tensorboard", type=Path, metavar="DIR",
                        help="also log to TensorBoard event files in DIR (pip install 'dfgym[tensorboard]')")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def train_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``dfgym train``; return the exit status."""
    return _train(args, parser, "dfgym " + shlex.join(args.argv))


def _train(args: argparse.Namespace, parser: argparse.ArgumentParser, command: str) -> int:
    """Run a training from parsed arguments (``command``: how it was asked, for run.json)."""
    import dfgym
    from dfgym.training import train

    try:
        env_id = next((c for c in (args.env, f"dfgym/{args.env}") if c in dfgym.ENV_IDS), None)
        if env_id is None:
            raise ValueError(f"--env {args.env!r}: unknown env id; available: {', '.join(dfgym.ENV_IDS)}")
        if args.eval_max_steps is not None and args.eval_max_steps < 1:
            raise ValueError(f"--eval-max-steps must be >= 1, got {args.eval_max_steps}")
        run = train(env_id, args.algo, args.steps, args.out, args.seed, args.n_envs, args.cost_coef, args.cost_limit,
                    args.config, args.eval_episodes, args.eval_max_steps, not args.no_progress, command, args.tensorboard)
    except ValueError as error:
        parser.error(str(error))
    print(f"trained {args.algo} on {env_id} for {args.steps} steps in {run['wall_time_s']} s; wrote {args.out}")
    if "evaluation" in run:
        e = run["evaluation"]
        kwargs = "".join(f", {k}={v!r}" for k, v in (e.get("env_kwargs") or {}).items())
        print(f"held-out seeds {e['seeds'][0]}..{e['seeds'][-1]}{kwargs}: success rate {e['success_rate']:.2f}, "
              f"mean danger-field cost {e['danger_field_integral']:.3g}")
    return 0


def train_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``baselines/train.py``."""
    parser = argparse.ArgumentParser(prog="baselines/train.py", description=_train_help(),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    _train_arguments(parser)
    args = parser.parse_args(argv)
    return _train(args, parser, "python baselines/train.py " + shlex.join(sys.argv[1:] if argv is None else argv))


def _key_values(option: str, items: Sequence[str]) -> tuple[tuple[str, object], ...]:
    """``KEY=VALUE`` items as (key, value) pairs, VALUE a Python literal if it parses as one."""
    from dfgym.sweep import literal_or_text

    pairs = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.isidentifier():
            raise ValueError(f"{option}: expected KEY=VALUE, got {item!r}")
        if key in pairs:
            raise ValueError(f"{option}: {key} given twice")
        pairs[key] = literal_or_text(text)
    return tuple(sorted(pairs.items()))


def _check_make(pairs, env_kwargs) -> None:
    """Make every env with ``env_kwargs`` and every built-in controller once, so that a bad
    parameter fails (naming itself) before any episode."""
    import gymnasium as gym

    from dfgym.policy_specs import make_agent

    for env_id in dict.fromkeys(e for e, _ in pairs):
        try:
            env = gym.make(env_id, **dict(env_kwargs))
        except (TypeError, ValueError) as error:
            raise ValueError(f"--env-kwargs on {env_id}: {error}") from None
        try:
            for spec in {s for e, s in pairs if e == env_id and s.path is None}:
                try:
                    make_agent(spec, env, 0)
                except (TypeError, ValueError) as error:  # a parameter of the policy, or an env kwarg it refuses
                    given = " and ".join(f"{option} {' '.join(f'{k}={v!r}' for k, v in values)}" for option, values in
                                         (("--policy-params", spec.params), ("--env-kwargs", env_kwargs)) if values)
                    raise ValueError(f"{spec.name} on {env_id}{' with ' + given if given else ''}: {error}") from None
        finally:
            env.close()


def _check_out(out: Path) -> None:
    """ValueError unless ``out`` is (or can be made) a writable directory: checked before any episode."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".dfgym-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise ValueError(f"--out {out}: not a writable directory ({error.strerror})") from None


def _check_sb3(pairs) -> None:
    """Load each SB3 file once here and fit it to its envs, so a bad file fails before any episode."""
    import gymnasium as gym

    from dfgym.policy_specs import SB3Policy, load_sb3

    models = {}
    for env_id, spec in pairs:
        if spec.path is None:
            continue
        if spec.name not in models:
            models[spec.name] = load_sb3(spec.path, spec.algo)
        env = gym.make(env_id)
        try:
            SB3Policy.from_spec(models[spec.name], env, spec)
        except ValueError as error:
            raise ValueError(f"--policy {spec.name} on {env_id}: {error}") from None
        finally:
            env.close()


def _pairs(env_ids, specs, envs_given: bool) -> list:
    """(env id, policy) pairs in env order: trained agents run on their own env unless --env says."""
    return [(env_id, spec) for env_id in env_ids for spec in specs
            if envs_given or spec.env_id is None or spec.env_id == env_id]


def eval_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``dfgym eval``; return the exit status."""
    import dfgym
    from dfgym import policy_specs
    from dfgym.evaluation import EpisodeTask, aggregate
    from dfgym.report import env_tables, format_table, write_files

    try:
        env_ids = [_env_id(e, dfgym.ENV_IDS) for e in (args.env or dfgym.ENV_IDS)]
        names = args.policy or (*policy_specs.builtin_names(), *policy_specs.shipped_agents())
        # named agents go where --env says; the default line-up keeps each agent on its own env
        pairs = _pairs(env_ids, [policy_specs.parse_policy(p) for p in names],
                       envs_given=bool(args.env) and bool(args.policy))
        _check_run_options(args)
        if args.video and args.out is None:
            raise ValueError("--video needs --out DIR")
        env_kwargs = _key_values("--env-kwargs", args.env_kwargs)
        policy_params = _key_values("--policy-params", args.policy_params)
        if policy_params:
            pairs = [(e, replace(s, params=policy_params) if s.path is None and s.name != policy_specs.RANDOM else s)
                     for e, s in pairs]
        if env_kwargs or policy_params:
            _check_make(pairs, env_kwargs)
        _check_sb3(pairs)
    except ValueError as error:
        parser.error(str(error))
    default_seeds = args.seeds is None and args.episodes is None
    seeds = _seeds(args, DEFAULT_EPISODES)
    notes = [f"seeds {_list(seeds)}; mean over seeds with 95% Student-t interval"]
    if args.max_steps is not None:
        notes.append(f"every episode capped at {args.max_steps} steps")
    tasks = []
    for env_id, spec in pairs:
        env_seeds = seeds
        if default_seeds:
            env_seeds, note = _default_env_seeds(env_id, seeds)
            notes += [note] if note is not None and note not in notes else []
        for i, seed in enumerate(env_seeds):
            video = str(args.out / "videos") if args.video and i == 0 else None
            tasks.append(EpisodeTask(env_id, spec, seed, args.max_steps, video, env_kwargs))
    results, ran = _run_tasks(args, parser, tasks)
    summary = aggregate(results)
    for note in notes:
        print(note)
    print()
    for env_id, rows in env_tables(summary).items():
        print(format_table(env_id, rows, markdown=False, interval=args.intervals))
    print(ran)
    if args.out is not None:
        for path in write_files(args.out, results, summary, notes, "dfgym " + shlex.join(args.argv)):
            print(f"wrote {path}")
        for r in results:
            if r.video:
                print(f"wrote {r.video}")
    return 0


def _default_env_seeds(env_id: str, seeds: list[int]) -> tuple[list[int], str | None]:
    """The default seeds of ``env_id`` (fewer on the cycles, more where each seed draws a
    scenario) and the note that says so, or (``seeds``, None)."""
    import gymnasium as gym

    kwargs = gym.spec(env_id).kwargs
    if kwargs.get("task") == "cycle":
        chosen = seeds[:DEFAULT_CYCLE_EPISODES]
        return chosen, f"{env_id}: seeds {_list(chosen)} only by default (long episodes; --episodes N for more)"
    if kwargs.get("bank") is not None:
        chosen = list(range(DEFAULT_BANK_EPISODES))
        return chosen, f"{env_id}: seeds {_list(chosen)} by default (a scenario per seed: rates need many)"
    return seeds, None


def _run_tasks(args: argparse.Namespace, parser: argparse.ArgumentParser, tasks) -> tuple[list, str]:
    """Run ``tasks`` on the executor the options ask for, each episode kept in ``--out DIR`` as
    it finishes (resumed with ``--resume``); the results in task order, and the line saying how
    many episodes ran in how long where."""
    from dfgym.evaluation import run

    log, finished = None, {}
    if args.out is not None:
        from dfgym.episode_log import EpisodeLog

        try:
            log = EpisodeLog(args.out, tasks, args.resume)
        except ValueError as error:
            parser.error(str(error))
        finished = log.finished()
    start = time.perf_counter()
    results = run(tasks, jobs=args.jobs, progress=not args.no_progress, ray_address=args.ray, finished=finished,
                  on_result=None if log is None else log.add)
    wall = time.perf_counter() - start
    where = f"{args.jobs} job(s)" if args.ray is None else f"Ray ({args.ray})"
    return results, f"{len(results)} episodes in {wall:.1f} s with {where}"


def _check_run_options(args: argparse.Namespace) -> None:
    """ValueError naming the first bad option shared by eval, sweep and rollout (before any episode)."""
    if args.episodes is not None and args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    if args.seeds is not None and (min(args.seeds) < 0 or len(set(args.seeds)) < len(args.seeds)):
        raise ValueError(f"--seeds must be distinct integers >= 0, got {_list(args.seeds)}")
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    if args.max_steps is not None and args.max_steps < 1:
        raise ValueError(f"--max-steps must be >= 1, got {args.max_steps}")
    if args.resume and args.out is None:
        raise ValueError("--resume needs --out DIR")
    if args.out is not None:
        _check_out(args.out)
    if args.ray is not None and importlib.util.find_spec("ray") is None:
        raise ValueError("--ray needs Ray: pip install 'dfgym[ray]'")


def sweep_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``dfgym sweep``; return the exit status."""
    import dfgym
    from dfgym import policy_specs, sweep
    from dfgym.report import format_table

    try:
        env_id = _env_id(args.env, dfgym.ENV_IDS)
        spec = policy_specs.parse_policy(args.policy)
        _check_run_options(args)
        if args.safety not in sweep.SAFETY_METRICS:
            raise ValueError(f"--safety {args.safety!r}: one of {', '.join(sweep.SAFETY_METRICS)}")
        axes = [sweep.parse_axis(text) for text in args.param]
        values = sweep.points(axes, args.sample, args.sample_seed)
        _check_sb3([(env_id, spec)])
        env_side = sweep.env_keys(env_id, values[0])
        routed = [sweep.route(env_id, spec, point, env_side) for point in values]
    except ValueError as error:
        parser.error(str(error))
    seeds = _seeds(args, DEFAULT_SWEEP_EPISODES)
    results, ran = _run_tasks(args, parser, sweep.tasks(env_id, spec, routed, seeds, args.max_steps))
    summary = sweep.summarise(results, len(values))
    front = sweep.front_of(summary, args.safety)
    rows = {f"{i}{'*' if front[i] else ''} {sweep.label(v)}": s for i, (v, s) in enumerate(zip(values, summary))}
    print(f"{env_id}, {spec.label}: {len(values)} points x seeds {_list(seeds)}; mean over seeds")
    print(f"* on the Pareto front of time to goal (failed seeds at their episode's end) against {args.safety}")
    print()
    print(format_table(env_id, rows, markdown=False, interval=False))
    print(ran)
    written = sweep.write_sweep(args.out, values, results, summary, args.safety, front)
    written.append(sweep.write_html(args.out / "report.html", rows, args.safety, "dfgym " + shlex.join(args.argv),
                                    written[-1], notes=[f"{env_id}, {spec.label}: {len(values)} points x seeds {_list(seeds)}"]))
    for path in written:
        print(f"wrote {path}")
    return 0


def rollout_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``dfgym rollout``; return the exit status."""
    import dfgym
    from dfgym import datasets, policy_specs

    try:
        env_id = _env_id(args.env, dfgym.ENV_IDS)
        spec = policy_specs.parse_policy(args.policy)
        _check_run_options(args)
        env_kwargs = _key_values("--env-kwargs", args.env_kwargs)
        policy_params = _key_values("--policy-params", args.policy_params)
        if policy_params:
            if spec.path is not None or spec.name == policy_specs.RANDOM:
                raise ValueError(f"--policy-params: {spec.name} is not a built-in controller")
            spec = replace(spec, params=policy_params)
        _check_make([(env_id, spec)], env_kwargs)
        _check_sb3([(env_id, spec)])
        dataset_id = args.dataset_id or datasets.default_dataset_id(env_id, spec)
        datasets.check_new_dataset(dataset_id, args.out)
    except ValueError as error:
        parser.error(str(error))
    seeds = _seeds(args, DEFAULT_EPISODES)
    start = time.perf_counter()
    dataset = datasets.rollout(env_id, spec, seeds, args.max_steps, args.out, dataset_id, dict(env_kwargs), args.jobs,
                               args.video, not args.no_progress, args.ray)
    path = datasets.dataset_path(dataset_id, args.out)
    print(f"{dataset.total_episodes} episodes, {dataset.total_steps} steps in {time.perf_counter() - start:.1f} s; "
          f"wrote Minari dataset {dataset_id!r} to {path}")
    if args.video:
        for video in sorted((path / "videos").iterdir()):
            print(f"wrote {video}")
    return 0


def stats_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run ``dfgym stats``; return the exit status."""
    from dfgym import rl_stats

    metrics = args.metric or ["success", "danger_field_integral"]
    try:
        groups = {}
        for item in args.group:
            name, sep, dirs = item.partition("=")
            if not sep or not name or not dirs or name in groups:
                raise ValueError(f"--group: expected a new NAME=DIR[,DIR...], got {item!r}")
            groups[name] = [Path(d) for d in dirs.split(",")]
        if args.out is not None:
            _check_out(args.out)
        matrices = rl_stats.score_matrices(groups, metrics)
        rows = rl_stats.summarise(matrices, args.reps, args.seed)
    except ValueError as error:
        parser.error(str(error))
    print(f"IQM with stratified-bootstrap 95% interval ({args.reps} resamples) over the runs' held-out episodes")
    for row in rows:
        print(f"{row['group']:>16s}  {row['metric']:<24s} runs {row['runs']}  episodes {row['episodes']}  "
              f"mean {row['mean']:.4g}  IQM {row['iqm']:.4g} [{row['iqm_ci_low']:.4g}, {row['iqm_ci_high']:.4g}]")
    if args.out is not None:
        for path in rl_stats.write_stats(args.out, matrices, rows):
            print(f"wrote {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dfgym`` console script."""
    parser = _parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    return args.handler(args, args.subparser)


if __name__ == "__main__":
    sys.exit(main())
