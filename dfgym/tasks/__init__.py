"""Tasks: the goal and the end of an episode (:class:`~dfgym.tasks.base.Task`), by name.

``reach_point``: section 4's planar reach; ``reach_pose``: a random reachable pose in the
human cell; ``cycle``: section 6's back and forth between two goals.
"""

from __future__ import annotations

from dfgym.cells import split_params
from dfgym.tasks.base import Task
from dfgym.tasks.cycle import Cycle
from dfgym.tasks.reach_point import ReachPoint
from dfgym.tasks.reach_pose import ReachPose

TASKS = {"reach_point": ReachPoint, "reach_pose": ReachPose, "cycle": Cycle}


class UnknownEnvParameter(TypeError):
    """Keyword arguments that neither an env's cell nor its task takes (``names``; gym.make
    raises a copy of the message only, with this error as its ``__cause__``)."""

    def __init__(self, message: str, names=()) -> None:
        super().__init__(message)
        self.names = tuple(names)


def make_task(name: str, params: dict) -> Task:
    """The task ``name`` with keyword ``params`` (TypeError naming any it does not take)."""
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; known tasks: {', '.join(TASKS)}")
    own, unknown = split_params(TASKS[name], params)
    if unknown:
        raise UnknownEnvParameter(f"unknown env parameter(s) {', '.join(map(repr, unknown))} (neither the cell "
                                  f"nor the task {name!r} takes them)", unknown)
    return TASKS[name](**own)


__all__ = ["TASKS", "Cycle", "ReachPoint", "ReachPose", "Task", "UnknownEnvParameter", "make_task"]
