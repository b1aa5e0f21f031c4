"""Policies by name for the evaluation: controllers, seeded random actions, trained agents.

A policy spec is a built-in name (``dfgym.policies.POLICY_NAMES`` or ``random``), the name of a
shipped agent (:func:`shipped_agents`, e.g. ``ppo-planar``), a ``dfgym train`` output directory
(its ``run.json`` says how to feed the agent), or ``PATH.zip:ALGO`` with ALGO one of
:data:`SB3_ALGOS` (an SB3 file trained on the Dict or flattened observation, acting every step).
Every policy answers SB3's ``predict(obs, state=None, episode_start=None, deterministic=True)
-> (action, state)`` on the env's Dict observation.

SB3 files are pickles: loading one runs code from it. Load only files you trust.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import gymnasium as gym
import numpy as np

from dfgym._checks import boolean, fraction, offset_scales

RANDOM = "random"
SB3_ALGOS = ("a2c", "ppo", "sac", "td3")
"""Stable-Baselines3 algorithms whose .zip files ``PATH.zip:ALGO`` loads."""
_SB3_CLASS = {"ppo": "ppo", "sac": "sac", "ppo-lag": "ppo"}
"""SB3 algorithm of each ``dfgym train --algo``."""


def builtin_names() -> tuple[str, ...]:
    """The shipped controllers (``dfgym.policies.POLICY_NAMES``) and ``random``."""
    from dfgym.policies import POLICY_NAMES

    return (*POLICY_NAMES, RANDOM)


def shipped_agents() -> dict[str, Path]:
    """The agents shipped in ``baselines/agents/`` (name -> directory), sorted by name."""
    root = Path(str(resources.files("dfgym.baselines"))) / "agents"
    return {d.name: d for d in sorted(root.iterdir()) if (d / "run.json").is_file()} if root.is_dir() else {}


@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy: a built-in ``name``, or an SB3 file ``path`` trained with ``algo``.

    Trained runs also say their ``env_id``, the ``decision_period`` at which the agent acts
    (its action is held in between, as :class:`dfgym.wrappers.DecisionPeriod` does in
    training) and whether it sees :class:`dfgym.wrappers.AgentObservation` vectors (with the
    goal offset if ``goal_offset``, log-sized with ``offset_scales``).
    """

    name: str
    path: str | None = None
    algo: str | None = None
    env_id: str | None = None
    decision_period: int = 1
    agent_observation: bool = False
    goal_offset: bool = False
    offset_scales: tuple | None = None
    velocity_target: float | None = None
    """The fraction of the speed limits a unit action asks for, for agents acting through
    :class:`dfgym.wrappers.VelocityTarget` (None: the action is the env's)."""
    run_label: str | None = None
    params: tuple[tuple[str, object], ...] = ()
    """Keyword parameters of a built-in controller (``make_policy(name, env, **params)``)."""

    @property
    def label(self) -> str:
        """Row label in tables: the name (with its parameters, ``passivity(alpha=0.5)``), a shipped
        agent's name, or ``algo:file-stem``."""
        if self.run_label is not None:
            return self.run_label
        if self.path is not None:
            return f"{self.algo}:{Path(self.path).stem}"
        return self.name + (f"({', '.join(f'{k}={v!r}' for k, v in self.params)})" if self.params else "")


def _run_spec(directory: Path, spec: str, label: str | None = None) -> PolicySpec:
    """The spec of a ``dfgym train`` run directory (``run.json`` and ``model.zip``).

    Its table label is ``label``, by default ``algo:directory-name``.
    """
    try:
        run = json.loads((directory / "run.json").read_text())
        algo, env_id, period = run["algo"], run["env_id"], int(run["decision_period"])
        goal_offset = boolean("goal_offset", run.get("goal_offset", False))  # absent in older runs
        scales = offset_scales(run.get("offset_scales"), goal_offset)  # likewise
        velocity_target = run.get("velocity_target")
        if velocity_target is not None:
            velocity_target = fraction("velocity_target", velocity_target)
        sb3 = _SB3_CLASS[algo]
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"--policy {spec!r}: {directory / 'run.json'} is not a valid dfgym train record ({type(error).__name__}: {error})") from None
    model = directory / "model.zip"
    if not model.is_file():
        raise ValueError(f"--policy {spec!r}: no model.zip in {directory}")
    return PolicySpec(name=spec, path=str(model), algo=sb3, env_id=env_id, decision_period=period,
                      agent_observation=True, goal_offset=goal_offset, offset_scales=scales,
                      velocity_target=velocity_target,
                      run_label=label or f"{algo}:{directory.resolve().name}")


def parse_policy(spec: str) -> PolicySpec:
    """Parse ``spec``; raise ValueError listing what is available if it names nothing known."""
    shipped = shipped_agents()
    if spec in shipped:
        return _run_spec(shipped[spec], spec, spec)
    if (Path(spec) / "run.json").is_file():
        return _run_spec(Path(spec), spec)
    path, sep, algo = spec.rpartition(":")
    if sep and path.endswith(".zip"):
        if algo.lower() not in SB3_ALGOS:
            raise ValueError(f"--policy {spec!r}: unknown SB3 algorithm {algo!r}; use PATH.zip:ALGO with ALGO one of {', '.join(SB3_ALGOS)}")
        if not Path(path).is_file():
            raise ValueError(f"--policy {spec!r}: no such file {path!r}")
        return PolicySpec(name=spec, path=path, algo=algo.lower())
    if spec.endswith(".zip"):
        raise ValueError(f"--policy {spec!r}: say which SB3 algorithm trained it, as PATH.zip:ALGO with ALGO one of {', '.join(SB3_ALGOS)}")
    names = builtin_names()
    if spec not in names:
        raise ValueError(f"--policy {spec!r}: unknown policy; available: {', '.join((*names, *shipped))}, "
                         f"a dfgym train output DIR, or PATH.zip:ALGO ({', '.join(SB3_ALGOS)})")
    return PolicySpec(name=spec)


_ALGO_MARKERS = (("clip_range", "ppo"), ("target_entropy", "sac"), ("policy_delay", "td3"), ("gae_lambda", "a2c"))
"""An attribute SB3 saves for one algorithm only (in this order: PPO also saves gae_lambda)."""


def saved_algo(path: str) -> str | None:
    """The SB3 algorithm a model file was saved by, read from its ``data`` entry (JSON; nothing
    is unpickled), or None if the file does not say."""
    try:
        with zipfile.ZipFile(path) as archive:
            keys = set(json.loads(archive.read("data")))
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError, OSError):
        return None
    return next((algo for key, algo in _ALGO_MARKERS if key in keys), None)


def load_sb3(path: str, algo: str):
    """Load an SB3 model (on the CPU); ValueError if the file is not a valid ``algo`` model
    (also when it holds another algorithm's model, Dict observations or not)."""
    import stable_baselines3

    saved = saved_algo(path)
    if saved is not None and saved != algo.lower():
        raise ValueError(f"--policy {path}:{algo}: the file holds a {saved.upper()} model; use {path}:{saved}")
    cls = getattr(stable_baselines3, algo.upper())
    try:
        return cls.load(path, device="cpu")
    except (zipfile.BadZipFile, KeyError, ValueError, EOFError, OSError, RuntimeError, TypeError, AttributeError,
            AssertionError) as error:
        raise ValueError(f"--policy {path}:{algo}: not a valid Stable-Baselines3 {algo.upper()} model ({type(error).__name__}: {error})") from None


class RandomPolicy:
    """Uniform actions in the env's Box action space, from ``np.random.default_rng(seed)``."""

    def __init__(self, action_space: gym.spaces.Box, seed: int) -> None:
        self._space = action_space
        self._rng = np.random.default_rng(seed)
        # rng.uniform(low, high) is low + (high - low) U in float64, U = rng.random(): the same
        # numbers, without its per-call checks of the bounds
        self._low = action_space.low.astype(np.float64)
        self._range = action_space.high.astype(np.float64) - self._low

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        uniform = self._low + self._range * self._rng.random(self._low.shape)
        return uniform.astype(self._space.dtype), state


class SB3Policy:
    """An SB3 model acting on the env's Dict observation, every ``decision_period`` calls.

    The model sees :class:`dfgym.wrappers.AgentObservation` vectors (with the goal offset if
    ``goal_offset``, log-sized with ``offset_scales``) if ``agent_observation``,
    otherwise the Dict observation, flattened if the model was trained so. Between decisions
    the last action is held, as :class:`dfgym.wrappers.DecisionPeriod` holds it in training;
    the count restarts when ``episode_start`` is true (and on a new policy: one per episode).
    With ``velocity_target``, the model's action is a joint-velocity target that every call turns
    into the env's action (an acceleration reference, or its inverse-dynamics torque on torque arms),
    as :class:`dfgym.wrappers.VelocityTarget` does in training.
    """

    def __init__(self, model, env: gym.Env, decision_period: int = 1, agent_observation: bool = False,
                 goal_offset: bool = False, velocity_target: float | None = None,
                 offset_scales: tuple | None = None) -> None:
        space = env.observation_space
        self._model = model
        self._transform = None
        if agent_observation:
            from dfgym.wrappers import AgentObservation

            view = AgentObservation(env, goal_offset, offset_scales)
            self._transform, expected = view.observation, view.observation_space.shape
        elif isinstance(space, gym.spaces.Dict) and not isinstance(model.observation_space, gym.spaces.Dict):
            self._transform = lambda obs: gym.spaces.flatten(space, obs)  # trained under FlattenObservation
            expected = gym.spaces.flatten_space(space).shape
        else:
            expected = None
        shape = model.observation_space.shape
        if expected is not None and shape != expected:
            raise ValueError(f"the SB3 model's observation shape {shape} differs from the {expected} it needs on "
                             f"{env.spec.id if env.spec else 'the env'}")
        if model.action_space.shape != env.action_space.shape:
            raise ValueError(f"the SB3 model's action shape {model.action_space.shape} differs from the env's {env.action_space.shape}")
        self._period, self._count = int(decision_period), 0
        self._held = (None, None)
        self._velocity = None
        if velocity_target is not None:
            from dfgym.wrappers import VelocityTarget

            self._velocity = VelocityTarget(env, velocity_target)  # checks the fraction

    @classmethod
    def from_spec(cls, model, env: gym.Env, spec: PolicySpec) -> SB3Policy:
        """``model`` acting on ``env`` as the run ``spec`` says (decision period, observation, actions)."""
        return cls(model, env, spec.decision_period, spec.agent_observation, spec.goal_offset,
                   spec.velocity_target, spec.offset_scales)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        if episode_start is not None and np.any(episode_start):
            self._count = 0
        if self._count % self._period == 0:
            model_obs = obs if self._transform is None else self._transform(obs)
            self._held = self._model.predict(model_obs, state=state, episode_start=episode_start, deterministic=deterministic)
        self._count += 1
        if self._velocity is None:
            return self._held
        return self._velocity.action(self._held[0], obs), self._held[1]


def make_agent(spec: PolicySpec, env: gym.Env, seed: int):
    """Build the policy ``spec`` for ``env`` (the random policy is seeded with ``seed``)."""
    if spec.path is not None:
        return SB3Policy.from_spec(load_sb3(spec.path, spec.algo), env, spec)
    if spec.name == RANDOM:
        return RandomPolicy(env.action_space, seed)
    from dfgym.policies import make_policy

    return make_policy(spec.name, env, **dict(spec.params))
