"""Roll out a policy and keep its episodes as a Minari dataset (``dfgym rollout``,
:func:`rollout`; ``pip install 'dfgym[data]'``), the offline-RL format of Farama's Minari.

An episode is a pure function of (env id, env keywords, policy, seed, max steps), as in the
evaluation: the same seeds give the same dataset, array for array, whatever ``jobs``. Each
episode stores what the env was given and returned, per Minari's layout: the Dict observation
(T + 1 entries, the reset's first), the action as executed (T, float32: the action space's dtype;
the policy's action is rounded to it before the step), reward, terminated, truncated (an
episode cut by ``max_steps`` ends truncated) and the info (T + 1 entries, the reset's first):
``cost``, ``cost_collision``, ``danger_field``, ``min_distance``, every other entry of the
env's info, and ``storage``, V of eq 10 (:func:`dfgym.evaluation.storage_function`; NaN where
the robot's spec gives no controller gains). The dataset records the env's spec (id and
keywords), so ``dataset.recover_environment()`` makes the same dfgym env.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import warnings
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np

from dfgym._checks import integer
from dfgym.evaluation import EpisodeTask, episode_env, run, storage_function, video_name
from dfgym.policy_specs import PolicySpec, parse_policy
from dfgym.video import EpisodeVideo


def default_dataset_id(env_id: str, policy: PolicySpec) -> str:
    """``dfgym/<env name>/<policy>-v0``, e.g. ``dfgym/PlanarReach-v1/passivity-v0``."""
    name = "".join(c if c.isalnum() else "-" for c in policy.label).strip("-")
    return f"dfgym/{env_id.split('/')[-1]}/{name}-v0"


def record_episode(task: EpisodeTask) -> dict:
    """Run one episode and return its arrays (module docstring) and ``seed``."""
    env, agent = episode_env(task)
    try:
        storage = storage_function(env)
        dtype = env.action_space.dtype
        obs, info = env.reset(seed=task.seed)
        observations, infos = [obs], [_info(info, obs, storage)]
        actions, rewards, terminations, truncations = [], [], [], []
        video = EpisodeVideo(env, info) if task.video_dir else None
        done = False
        while not done and (task.max_steps is None or len(actions) < task.max_steps):
            action = np.asarray(agent.predict(obs, deterministic=True)[0], dtype=dtype)
            obs, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            observations.append(obs)
            infos.append(_info(info, obs, storage))
            actions.append(action)
            rewards.append(reward)
            terminations.append(terminated)
            truncations.append(truncated)
            if video is not None:
                video.step(len(actions), info)
        truncations[-1] = truncations[-1] or not terminations[-1]  # cut by max_steps: a time limit
        if video is not None:
            video.write(Path(task.video_dir) / video_name(task))
    finally:
        env.close()
    return {
        "seed": task.seed,
        "observations": {key: np.stack([o[key] for o in observations]) for key in observations[0]},
        "actions": np.stack(actions),
        "rewards": np.array(rewards, dtype=np.float64),
        "terminations": np.array(terminations),
        "truncations": np.array(truncations),
        "infos": {key: np.array([i[key] for i in infos]) for key in infos[0]},
    }


def _info(info: dict, obs, storage) -> dict:
    return {**info, "storage": np.nan if storage is None else storage(obs)}


@contextlib.contextmanager
def _datasets_root(root: Path | None):
    """Minari's datasets root (``MINARI_DATASETS_PATH``) set to ``root`` while inside (for the
    whole process: concurrent rollouts into different roots must run in different processes)."""
    if root is None:
        yield
        return
    previous = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(Path(root).resolve())
    try:
        yield
    finally:
        if previous is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous


def dataset_path(dataset_id: str, root: Path | None = None) -> Path:
    """Where dataset ``dataset_id`` lives (under ``root``, default Minari's datasets root);
    ValueError for an id that is not Minari's ``namespace/name-vN``."""
    from minari.storage import get_dataset_path
    from minari.utils import parse_dataset_id

    try:
        parse_dataset_id(dataset_id)
    except Exception:  # minari raises errors of several kinds for bad ids
        raise ValueError(f"dataset_id {dataset_id!r}: not a Minari dataset id, [NAMESPACE/]NAME-vN") from None
    try:
        with _datasets_root(root):
            return Path(get_dataset_path(dataset_id))
    except OSError as error:
        raise ValueError(f"the Minari datasets root {root or '(MINARI_DATASETS_PATH)'} is not usable: {error}") from None


def check_new_dataset(dataset_id: str, root: Path | None = None) -> Path:
    """The path of a dataset still to be made; ValueError if Minari is missing or it exists."""
    try:
        import minari  # noqa: F401
    except ImportError:
        raise ValueError("datasets need Minari: pip install 'dfgym[data]'") from None
    path = dataset_path(dataset_id, root)
    if path.exists():
        raise ValueError(f"dataset {dataset_id!r} exists at {path}: choose another --dataset-id (or remove it)")
    return path


def rollout(env_id: str, policy: str | PolicySpec = "passivity", seeds: Sequence[int] = (0,),
            max_steps: int | None = None, root: Path | None = None, dataset_id: str | None = None,
            env_kwargs: dict | None = None, jobs: int = 1, video: bool = False, progress: bool = True,
            ray_address: str | None = None):
    """Run ``policy`` (any name or spec ``dfgym eval`` takes) on ``env_id`` for each seed and save
    the episodes as Minari dataset ``dataset_id`` (default :func:`default_dataset_id`) under
    ``root`` (default: Minari's datasets root, ``MINARI_DATASETS_PATH`` or ``~/.minari/datasets``);
    ``video``: also an MP4 (or GIF) per episode in the dataset's ``videos`` folder; ``jobs`` and
    ``ray_address`` run the episodes as :func:`dfgym.evaluation.run` does.
    Returns the ``minari.MinariDataset``."""
    spec = parse_policy(policy) if isinstance(policy, str) else policy
    seeds = [integer("seeds", s, 0) for s in seeds]
    if not seeds or len(set(seeds)) < len(seeds):
        raise ValueError(f"seeds must be distinct integers >= 0, at least one, got {seeds}")
    if max_steps is not None:
        max_steps = integer("max_steps", max_steps, 1)
    dataset_id = dataset_id or default_dataset_id(env_id, spec)
    path = check_new_dataset(dataset_id, root)
    env_kwargs = tuple(sorted((env_kwargs or {}).items()))
    # the videos wait beside the dataset: Minari creates its folder only if it does not exist
    staging = path.parent / f".{path.name}-videos"
    shutil.rmtree(staging, ignore_errors=True)  # left by a failed rollout
    video_dir = str(staging) if video else None
    tasks = [EpisodeTask(env_id, spec, seed, max_steps, video_dir, env_kwargs) for seed in seeds]
    try:
        episodes = run(tasks, jobs=jobs, progress=progress, ray_address=ray_address, episode=record_episode)
        description = (f"dfgym rollout: policy {spec.label} on {env_id}, seeds {', '.join(map(str, seeds))}"
                       + (f", at most {max_steps} steps" if max_steps else ""))
        dataset = _save(dataset_id, episodes, gym.make(env_id, **dict(env_kwargs)), spec.label, description, root)
        if video:
            staging.rename(path / "videos")
        return dataset
    except BaseException:
        shutil.rmtree(path, ignore_errors=True)  # half written (it did not exist): a retry is not refused
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _save(dataset_id: str, episodes: Sequence[dict], env: gym.Env, algorithm: str, description: str,
          root: Path | None):
    """``episodes`` (of :func:`record_episode`) as Minari dataset ``dataset_id`` of ``env`` (closed after)."""
    from minari import create_dataset_from_buffers
    from minari.data_collector import EpisodeBuffer

    import dfgym

    buffers = [EpisodeBuffer(id=i, seed=e["seed"], observations=e["observations"], actions=e["actions"],
                             rewards=e["rewards"], terminations=e["terminations"], truncations=e["truncations"],
                             infos=e["infos"]) for i, e in enumerate(episodes)]
    try:
        with _datasets_root(root), warnings.catch_warnings():
            # Minari's advice to name a code link and an e-mail: dfgym's version is in the requirements
            warnings.filterwarnings("ignore", message="`(code_permalink|author_email)` is set to None")
            return create_dataset_from_buffers(
                dataset_id, buffers, env=env, eval_env=env.spec, algorithm_name=algorithm, author="dfgym",
                description=f"{description} (dfgym {dfgym.__version__})", data_format="hdf5",
                requirements=[f"dfgym=={dfgym.__version__}"])
    finally:
        env.close()
