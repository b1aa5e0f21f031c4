"""Finished episodes on disk as they finish, so that an interrupted evaluation can resume.

``dfgym eval --out DIR`` keeps ``DIR/episodes/``: one file per finished episode, named by its
index in the run's task list, written to a temporary name, fsync'd and renamed (a file is
whole or absent, whatever kills the run), holding its metrics, series and video path. The
run's options (the tasks themselves) are in ``DIR/episodes/tasks.json``; ``--resume`` loads
the episodes already there, runs the others, and refuses a DIR whose tasks differ. Floats are
stored exactly (float64 arrays), so the final files equal an uninterrupted run's.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import asdict
from pathlib import Path

import numpy as np

from dfgym.evaluation import EpisodeResult, EpisodeTask

DIRECTORY = "episodes"
TASKS_FILE = "tasks.json"


class EpisodeLog:
    """The finished episodes of the run of ``tasks`` in ``out/episodes``.

    ``resume=False`` starts afresh (ValueError if ``out`` already holds episodes: pass
    ``resume`` or another directory); ``resume=True`` keeps what is there if it was written for
    the same tasks (ValueError naming the difference otherwise).
    """

    def __init__(self, out: Path, tasks: list[EpisodeTask], resume: bool) -> None:
        self.directory = Path(out) / DIRECTORY
        described = [_describe(task) for task in tasks]
        index = self.directory / TASKS_FILE
        if index.exists():
            if not resume:
                raise ValueError(f"--out {out} already holds episodes of a run: pass --resume to continue it, "
                                 "or choose another directory")
            try:
                recorded = json.loads(index.read_text())
            except (OSError, ValueError):
                raise ValueError(f"--out {out}: {index} is unreadable: not a dfgym eval or sweep directory") from None
            if recorded != described:
                raise ValueError(f"--out {out} was written with other options (envs, policies, seeds, "
                                 "--max-steps or --video; a sweep's --param, --sample, --sample-seed): resume it with "
                                 "the same ones, or choose another directory")
        else:
            self.directory.mkdir(parents=True, exist_ok=True)
            _write_atomically(index, json.dumps(described, indent=1).encode())

    def finished(self) -> dict[int, EpisodeResult]:
        """Index -> result of every episode already on disk."""
        results = {}
        for path in self.directory.glob("*.npz"):
            with np.load(path, allow_pickle=False) as data:
                head = json.loads(bytes(data["head"]).decode())
                series = {k[len("series_"):]: data[k] for k in data.files if k.startswith("series_")}
                metrics = dict(zip(head["metric_names"], data["metrics"].tolist()))
            results[int(path.stem)] = EpisodeResult(head["env_id"], head["policy"], head["seed"], metrics, series,
                                                    head["video"])
        return results

    def add(self, index: int, result: EpisodeResult) -> None:
        """Write episode ``index`` (atomically, fsync'd)."""
        names = list(result.metrics)
        head = dict(env_id=result.env_id, policy=result.policy, seed=result.seed, video=result.video,
                    metric_names=names)
        arrays = {"head": np.frombuffer(json.dumps(head).encode(), dtype=np.uint8),
                  "metrics": np.array([result.metrics[m] for m in names], dtype=np.float64),
                  **{f"series_{k}": np.asarray(v) for k, v in result.series.items()}}
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        _write_atomically(self.directory / f"{index:06d}.npz", buffer.getvalue())


def _describe(task: EpisodeTask) -> dict:
    """A task as JSON: what makes an episode (its video directory only as whether it has one),
    as it reads back from tasks.json (tuples as lists, other values as their repr)."""
    described = asdict(task)
    described["video_dir"] = task.video_dir is not None
    return json.loads(json.dumps(described, default=repr))


def _write_atomically(path: Path, data: bytes) -> None:
    temporary = path.with_suffix(".tmp")
    with temporary.open("wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(temporary, path)
    _sync_directory(path.parent)


def _sync_directory(directory: Path) -> None:
    """fsync a directory, so that a rename in it survives a crash."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
