"""Policies by name for the evaluation: the shipped controllers, seeded random actions, SB3 files.

A policy spec is a built-in name (``dfgym.policies.POLICY_NAMES`` or ``random``) or
``PATH.zip:ALGO`` with ALGO one of :data:`SB3_ALGOS`. Every policy answers SB3's
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)`` on
the env's Dict observation.

SB3 files are pickles: loading one runs code from it. Load only files you trust.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

RANDOM = "random"
SB3_ALGOS = ("a2c", "ppo", "sac", "td3")
"""Stable-Baselines3 algorithms whose .zip files ``PATH.zip:ALGO`` loads."""


def builtin_names() -> tuple[str, ...]:
    """The shipped controllers (``dfgym.policies.POLICY_NAMES``) and ``random``."""
    from dfgym.policies import POLICY_NAMES

    return (*POLICY_NAMES, RANDOM)


@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy: a built-in ``name``, or an SB3 file ``path`` trained with ``algo``."""

    name: str
    path: str | None = None
    algo: str | None = None

    @property
    def label(self) -> str:
        """Row label in tables: the name, or ``algo:file-stem`` for SB3 files."""
        return self.name if self.path is None else f"{self.algo}:{Path(self.path).stem}"


def parse_policy(spec: str) -> PolicySpec:
    """Parse ``spec``; raise ValueError listing what is available if it names nothing known."""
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
        raise ValueError(f"--policy {spec!r}: unknown policy; available: {', '.join(names)}, or PATH.zip:ALGO ({', '.join(SB3_ALGOS)})")
    return PolicySpec(name=spec)


def load_sb3(path: str, algo: str):
    """Load an SB3 model (on the CPU); ValueError if the file is not a valid ``algo`` model."""
    import stable_baselines3

    cls = getattr(stable_baselines3, algo.upper())
    try:
        return cls.load(path, device="cpu")
    except (zipfile.BadZipFile, KeyError, ValueError, EOFError, OSError, RuntimeError, TypeError, AttributeError) as error:
        raise ValueError(f"--policy {path}:{algo}: not a valid Stable-Baselines3 {algo.upper()} model ({type(error).__name__}: {error})") from None


class RandomPolicy:
    """Uniform actions in the env's Box action space, from ``np.random.default_rng(seed)``."""

    def __init__(self, action_space: gym.spaces.Box, seed: int) -> None:
        self._space = action_space
        self._rng = np.random.default_rng(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        low, high = self._space.low, self._space.high
        return self._rng.uniform(low, high).astype(self._space.dtype), state


class SB3Policy:
    """An SB3 model acting on the env's Dict observation, flattened if the model was trained so."""

    def __init__(self, model, env: gym.Env) -> None:
        space = env.observation_space
        self._model = model
        self._flatten_space = None
        if isinstance(space, gym.spaces.Dict) and not isinstance(model.observation_space, gym.spaces.Dict):
            self._flatten_space = space  # trained under gymnasium.wrappers.FlattenObservation
            expected = gym.spaces.flatten_space(space).shape
        else:
            expected = None
        shape = model.observation_space.shape
        if expected is not None and shape != expected:
            raise ValueError(f"the SB3 model's observation shape {shape} matches neither {env.spec.id if env.spec else 'the env'}'s "
                             f"Dict observation nor its flattened shape {expected}")
        if model.action_space.shape != env.action_space.shape:
            raise ValueError(f"the SB3 model's action shape {model.action_space.shape} differs from the env's {env.action_space.shape}")

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        if self._flatten_space is not None:
            obs = gym.spaces.flatten(self._flatten_space, obs)
        return self._model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def make_agent(spec: PolicySpec, env: gym.Env, seed: int):
    """Build the policy ``spec`` for ``env`` (the random policy is seeded with ``seed``)."""
    if spec.path is not None:
        return SB3Policy(load_sb3(spec.path, spec.algo), env)
    if spec.name == RANDOM:
        return RandomPolicy(env.action_space, seed)
    from dfgym.policies import make_policy

    return make_policy(spec.name, env)
