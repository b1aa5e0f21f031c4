"""Train Stable-Baselines3 agents on dfgym envs (``dfgym train`` and ``baselines/train.py`` parse the options).

Algorithms: ``ppo`` and ``sac`` (SB3's), and ``ppo-lag``, PPO on ``reward - lambda * cost``
with lambda raised by dual ascent on the episode cost (:mod:`dfgym.lagrangian`). Every env is
wrapped as :mod:`dfgym.wrappers` says: ``DecisionPeriod`` (the agent acts every
``decision_period`` control steps), ``CostPenalty`` (``--cost-coef``, or lambda), then
``AgentObservation``, and SB3's ``Monitor`` (a recipe's ``velocity_target``: ``VelocityTarget``
inside them all; its ``[precision_shaping]`` and ``[path_shaping]``: ``PrecisionShaping`` and
``PathShaping`` around ``CostPenalty``). ``--steps`` counts the agent's decisions.

Hyperparameters live in ``baselines/configs/<env name>.toml`` (installed with the package), one
table per algorithm. A run writes to ``--out``: ``model.zip``; ``run.json`` (the command, recipe,
seed, steps, wall time: everything the evaluation needs to load the agent, ``dfgym eval
--policy DIR``); ``progress.csv`` (SB3's logger), ``monitor.csv`` files (one row per training
episode, with its cost and success); ``checkpoints/``; ``evaluation.json``, the agent on
held-out seeds (``EVAL_SEED_BASE`` on) through :mod:`dfgym.evaluation`; and ``card.md`` with
``learning_curve.png`` (:mod:`dfgym.cards`). ``--tensorboard DIR`` also sends SB3's logger to
TensorBoard event files in DIR (``pip install 'dfgym[tensorboard]'``; ``tensorboard --logdir DIR``).
"""

from __future__ import annotations

import copy
import functools
import importlib.util
import json
import time
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import gymnasium as gym
import stable_baselines3
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import Logger, make_output_format
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
from tqdm import tqdm

from dfgym._checks import boolean, fraction, integer, non_negative, offset_scales, positive
from dfgym.cards import write_card
from dfgym.lagrangian import DualAscent, LagrangianCallback
from dfgym.wrappers import AgentObservation, CostPenalty, DecisionPeriod, PathShaping, PrecisionShaping, VelocityTarget

ALGOS = ("ppo", "sac", "ppo-lag")
"""Algorithms of ``dfgym train --algo``."""
EVAL_SEED_BASE = 10_000
"""Held-out evaluation seeds start here; training envs are seeded from ``--seed`` (small)."""
_LAGRANGIAN_KEYS = ("cost_limit", "lambda_lr", "lambda_initial", "lambda_max")


@dataclass(frozen=True)
class Recipe:
    """What a config file says for one (env, algo): wrappers, evaluation, hyperparameters."""

    env_id: str
    algo: str
    decision_period: int
    eval_episodes: int
    hyperparameters: dict = field(default_factory=dict)
    lagrangian: dict = field(default_factory=dict)
    goal_offset: bool = False
    offset_scales: tuple | None = None
    """Log-sized goal offsets of :class:`dfgym.wrappers.AgentObservation` (m, rad; None: raw)."""
    train_episode_steps: int | None = None
    """Control steps per training episode (the env's time limit if None); evaluation always
    runs the env's own time limit."""
    velocity_target: float | None = None
    """Agents act through :class:`dfgym.wrappers.VelocityTarget` with this fraction of the speed
    limits (None: on the env's action)."""
    precision_shaping: dict | None = None
    """``scale`` and ``tolerance`` of :class:`dfgym.wrappers.PrecisionShaping` in training (None: none)."""
    path_shaping: dict | None = None
    """``scale`` of :class:`dfgym.wrappers.PathShaping` in training (None: none)."""
    eval_env_kwargs: dict = field(default_factory=dict)
    """``gym.make`` keyword arguments of the held-out evaluation (PlanarRandom-v1: the bank's
    held-out scenarios, ``bank = "heldout"``); training uses the env's defaults."""


def config_path(env_id: str) -> Path:
    """The shipped config file of ``env_id`` (``baselines/configs/<name>.toml``)."""
    return Path(str(resources.files("dfgym.baselines"))) / "configs" / f"{env_id.split('/')[-1]}.toml"


_SHAPING_KEYS = {"precision_shaping": ("scale", "tolerance"), "path_shaping": ("scale",)}
"""The shaping tables of a recipe and their keys."""


def load_recipe(env_id: str, algo: str, path: Path | None = None) -> Recipe:
    """Read the recipe of (``env_id``, ``algo``) from ``path`` (default: the shipped config).

    A config may name a ``base`` file (relative to its own directory) whose keys and tables it
    updates, table by table.
    ``ppo-lag`` takes the ``[ppo]`` table, updated by its own ``[ppo-lag]`` table, whose keys
    ``cost_limit``, ``lambda_lr``, ``lambda_initial`` and ``lambda_max`` configure the multiplier.
    An algorithm table's ``goal_offset = true`` gives its agents the goal offset of
    :class:`dfgym.wrappers.AgentObservation` (log-sized if it also gives ``offset_scales = [m,
    rad]``); the other keys go to SB3. A top-level
    ``train_episode_steps`` shortens the training episodes (more goals per step of training);
    ``velocity_target = f`` makes the agents' actions joint-velocity targets (f of the limits);
    an ``[eval_env_kwargs]`` table gives the held-out evaluation's env keyword arguments; a
    ``[precision_shaping]`` table (``scale``, ``tolerance``) adds potential-based shaping in
    training (:class:`dfgym.wrappers.PrecisionShaping`, with the algorithm's ``gamma``), a
    ``[path_shaping]`` table (``scale``) that of :class:`dfgym.wrappers.PathShaping`.
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    path = config_path(env_id) if path is None else Path(path)
    if not path.is_file():
        raise ValueError(f"no training config for {env_id!r}: {path} does not exist")
    config = _read_config(path)
    tables = ("ppo", "ppo-lag") if algo == "ppo-lag" else (algo,)
    if not all(isinstance(config.get(t), dict) for t in tables):
        raise ValueError(f"config {path} has no [{'] and ['.join(tables)}] table for --algo {algo}")
    hyper = {k: v for t in tables for k, v in config[t].items()}
    lagrangian = {k: hyper.pop(k) for k in _LAGRANGIAN_KEYS if k in hyper}
    for key in ("goal_offset", "offset_scales"):
        if key in config:
            raise ValueError(f"config {path}: {key} belongs in an algorithm table ([ppo], [sac], [ppo-lag])")
    try:
        goal_offset = boolean("goal_offset", hyper.pop("goal_offset", False))
        scales = offset_scales(hyper.pop("offset_scales", None), goal_offset)
    except ValueError as error:
        raise ValueError(f"config {path}: {error}") from None
    if algo == "ppo-lag" and "cost_limit" not in lagrangian:
        raise ValueError(f"config {path}: [ppo-lag] needs a cost_limit")
    try:
        episode_steps = config.get("train_episode_steps")
        if episode_steps is not None:
            episode_steps = integer("train_episode_steps", episode_steps, 1)
        velocity = config.get("velocity_target")
        if velocity is not None:
            velocity = fraction("velocity_target", velocity)
        recipe = Recipe(env_id, algo, int(config["decision_period"]), int(config["eval_episodes"]), hyper,
                        lagrangian, goal_offset, scales, episode_steps, velocity)
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"config {path}: needs integers decision_period and eval_episodes, "
                         f"train_episode_steps >= 1 and velocity_target in (0, 1] if given ({error})") from None
    for name, keys in _SHAPING_KEYS.items():
        shaping = config.get(name)
        if shaping is not None:
            try:
                if not (isinstance(shaping, dict) and set(shaping) == set(keys)):
                    raise ValueError(f"must be a table of {' and '.join(keys)}, got {shaping!r}")
                shaping = {k: positive(f"{name}.{k}", v) for k, v in shaping.items()}  # finite and > 0
            except ValueError as error:
                raise ValueError(f"config {path}: {name}: {error}") from None
            recipe = replace(recipe, **{name: shaping})
    eval_env_kwargs = config.get("eval_env_kwargs", {})
    if eval_env_kwargs:
        try:
            if not isinstance(eval_env_kwargs, dict):
                raise ValueError("must be a table")
            json.dumps(eval_env_kwargs)  # recorded in run.json
            gym.make(env_id, **eval_env_kwargs).close()
        except (TypeError, ValueError) as error:
            raise ValueError(f"config {path}: eval_env_kwargs {eval_env_kwargs!r}: {error}") from None
    return replace(recipe, eval_env_kwargs=eval_env_kwargs)


def _read_config(path: Path) -> dict:
    """The TOML file at ``path`` merged onto its ``base``, if it names one."""
    try:
        config = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"config {path}: not a readable TOML file ({error})") from None
    base = config.pop("base", None)
    if base is None:
        return config
    merged = _read_config(path.parent / base)
    for key, value in config.items():
        merged[key] = {**merged[key], **value} if isinstance(value, dict) and isinstance(merged.get(key), dict) else value
    return merged


def make_agent_env(env_id: str, decision_period: int, cost_coef: float = 0.0, goal_offset: bool = False,
                   velocity_target: float | None = None, precision_shaping: dict | None = None, gamma: float = 0.99,
                   offset_scales: tuple | None = None, path_shaping: dict | None = None, **env_kwargs) -> gym.Env:
    """``gym.make(env_id)`` in the agents' wrappers (module docstring), without Monitor;
    ``precision_shaping``: PrecisionShaping's scale and tolerance, ``path_shaping``: PathShaping's scale,
    with discount ``gamma``."""
    env = gym.make(env_id, **env_kwargs)
    if velocity_target is not None:
        env = VelocityTarget(env, velocity_target)
    env = CostPenalty(DecisionPeriod(env, decision_period), cost_coef)
    if precision_shaping is not None:  # outside CostPenalty: info["task_reward"] stays the env's reward
        env = PrecisionShaping(env, precision_shaping["scale"], precision_shaping["tolerance"], gamma)
    if path_shaping is not None:
        env = PathShaping(env, path_shaping["scale"], gamma)
    return AgentObservation(env, goal_offset, offset_scales)


class ProgressBar(BaseCallback):
    """A tqdm bar over the training decisions."""

    def __init__(self, total: int, enabled: bool = True) -> None:
        super().__init__()
        self._total, self._enabled = total, enabled

    def _on_training_start(self) -> None:
        self._bar = tqdm(total=self._total, desc="training", unit="step", disable=not self._enabled)

    def _on_step(self) -> bool:
        self._bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self._bar.close()


CHECKPOINTS = 5
"""Checkpoints saved during a run (evenly spaced)."""


def train(
    env_id: str,
    algo: str,
    steps: int,
    out: Path,
    seed: int = 0,
    n_envs: int = 1,
    cost_coef: float = 0.0,
    cost_limit: float | None = None,
    config: Path | None = None,
    eval_episodes: int | None = None,
    eval_max_steps: int | None = None,
    progress: bool = True,
    command: str | None = None,
    tensorboard: Path | None = None,
) -> dict:
    """Train ``algo`` on ``env_id`` for ``steps`` decisions, write ``out`` (module docstring).

    Returns the run record written to ``out/run.json``. ``cost_coef`` is the fixed penalty of
    ``ppo``/``sac``; ``cost_limit`` overrides the config's limit of ``ppo-lag``.
    """
    steps, seed, n_envs = integer("steps", steps, 1), integer("seed", seed, 0), integer("n_envs", n_envs, 1)
    recipe = load_recipe(env_id, algo, config)
    cost_coef = non_negative("cost_coef", cost_coef)
    if algo == "ppo-lag" and cost_coef:
        raise ValueError("--cost-coef does not apply to ppo-lag, whose coefficient is the multiplier (use --cost-limit)")
    if cost_limit is not None:
        if algo != "ppo-lag":
            raise ValueError(f"--cost-limit applies to ppo-lag only, not {algo}")
        recipe = replace(recipe, lagrangian={**recipe.lagrangian, "cost_limit": float(cost_limit)})
    episodes = recipe.eval_episodes if eval_episodes is None else integer("eval_episodes", eval_episodes, 0)
    if tensorboard is not None and importlib.util.find_spec("tensorboard") is None:
        raise ValueError("--tensorboard needs TensorBoard: pip install 'dfgym[tensorboard]'")
    out = Path(out)
    if (out / "model.zip").exists():
        raise ValueError(f"--out {out} already holds a trained model; choose another directory")
    out.mkdir(parents=True, exist_ok=True)
    multiplier = DualAscent(**_multiplier_args(recipe.lagrangian)) if algo == "ppo-lag" else None

    torch.set_num_threads(1)  # small MLPs: threads only compete with the env processes
    limit = {} if recipe.train_episode_steps is None else {"max_episode_steps": recipe.train_episode_steps}
    vec_env = make_vec_env(
        functools.partial(make_agent_env, env_id, recipe.decision_period, cost_coef=cost_coef,
                          goal_offset=recipe.goal_offset, velocity_target=recipe.velocity_target,
                          precision_shaping=recipe.precision_shaping, path_shaping=recipe.path_shaping,
                          gamma=recipe.hyperparameters.get("gamma", 0.99), offset_scales=recipe.offset_scales, **limit),
        n_envs=n_envs, seed=seed, monitor_dir=str(out / "monitor"),
        monitor_kwargs={"info_keywords": ("episode_cost", "is_success")},
        vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv,
        vec_env_kwargs={"start_method": "spawn"} if n_envs > 1 else None,
    )
    try:
        cls = stable_baselines3.SAC if algo == "sac" else stable_baselines3.PPO
        try:
            # a copy: SB3 writes into policy_kwargs (use_sde), which would change the recorded recipe
            model = cls("MlpPolicy", vec_env, seed=seed, device="cpu", verbose=0, **copy.deepcopy(recipe.hyperparameters))
        except TypeError as error:
            raise ValueError(f"config of {env_id} [{algo}]: {error}") from None
        formats = [make_output_format("csv", str(out))]
        if tensorboard is not None:
            formats.append(make_output_format("tensorboard", str(tensorboard)))
        model.set_logger(Logger(str(out), formats))
        callbacks = [
            ProgressBar(steps, enabled=progress),
            CheckpointCallback(max(1, steps // (CHECKPOINTS * n_envs)), str(out / "checkpoints"), name_prefix="model"),
        ]
        if multiplier is not None:
            callbacks.append(LagrangianCallback(multiplier))
        start = time.perf_counter()
        try:
            model.learn(total_timesteps=steps, callback=callbacks)
        finally:
            model.logger.close()
        wall = time.perf_counter() - start
        model.save(out / "model.zip")
    finally:
        vec_env.close()

    import dfgym

    run = {
        "env_id": env_id, "algo": algo, "steps": steps, "seed": seed, "n_envs": n_envs,
        "decision_period": recipe.decision_period, "goal_offset": recipe.goal_offset,
        "offset_scales": recipe.offset_scales,
        "train_episode_steps": recipe.train_episode_steps, "velocity_target": recipe.velocity_target,
        "precision_shaping": recipe.precision_shaping, "path_shaping": recipe.path_shaping,
        "eval_env_kwargs": recipe.eval_env_kwargs,
        "cost_coef": cost_coef,
        "lagrangian": {**recipe.lagrangian, "final_lambda": multiplier.value} if multiplier else None,
        "hyperparameters": recipe.hyperparameters, "command": command, "wall_time_s": round(wall, 1),
        "versions": {"dfgym": dfgym.__version__, "stable_baselines3": stable_baselines3.__version__,
                     "torch": torch.__version__, "gymnasium": gym.__version__},
    }
    (out / "run.json").write_text(json.dumps(run, indent=2) + "\n")
    if episodes:
        run["evaluation"] = evaluate_run(out, episodes, eval_max_steps, jobs=n_envs, progress=progress)
        (out / "run.json").write_text(json.dumps(run, indent=2) + "\n")
    write_card(out)
    return run


def _multiplier_args(lagrangian: dict) -> dict:
    names = {"cost_limit": "cost_limit", "lambda_lr": "lr", "lambda_initial": "initial", "lambda_max": "lambda_max"}
    if "lambda_lr" not in lagrangian:
        raise ValueError("ppo-lag needs lambda_lr in its [ppo-lag] config table")
    return {names[k]: v for k, v in lagrangian.items()}


def evaluate_run(out: Path, episodes: int, max_steps: int | None = None, jobs: int = 1, progress: bool = True) -> dict:
    """Evaluate the agent in ``out`` on held-out seeds (with its recipe's ``eval_env_kwargs``);
    write ``out/evaluation.json``; return its summary."""
    from dfgym.evaluation import EpisodeTask, aggregate, run
    from dfgym.policy_specs import parse_policy

    spec = parse_policy(str(out))
    env_kwargs = json.loads((out / "run.json").read_text()).get("eval_env_kwargs") or {}
    seeds = list(range(EVAL_SEED_BASE, EVAL_SEED_BASE + episodes))
    results = run([EpisodeTask(spec.env_id, spec, s, max_steps, env_kwargs=tuple(sorted(env_kwargs.items())))
                   for s in seeds], jobs=min(jobs, episodes), progress=progress)
    summary = next(iter(aggregate(results).values()))
    record = {
        "seeds": seeds, "max_steps": max_steps, "env_kwargs": env_kwargs,
        "success_rate": summary["success"].mean, "danger_field_integral": summary["danger_field_integral"].mean,
        "episodes": [{"seed": r.seed, **r.metrics} for r in results],
    }
    (out / "evaluation.json").write_text(json.dumps(record, indent=2, allow_nan=True) + "\n")
    return {k: record[k] for k in ("seeds", "max_steps", "env_kwargs", "success_rate", "danger_field_integral")}
