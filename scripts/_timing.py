"""Shared timing helpers of the benchmark scripts."""

from __future__ import annotations

import statistics
import timeit


def median_seconds(stmt, number: int, repeat: int) -> float:
    """Median over ``repeat`` timings of the time per call of ``stmt`` (``number`` calls each)."""
    return statistics.median(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def paired_seconds(stmt, baseline, rounds: int) -> list[tuple[float, float]]:
    """(seconds of ``stmt()``, seconds of ``baseline()``) of each of ``rounds`` rounds, which time
    the baseline and then ``stmt`` back to back: on a shared machine, whose slow and fast spells
    last minutes, both then run in the same spell (take the median of the rounds' ratios)."""
    pairs = []
    for _ in range(rounds):
        start = timeit.default_timer()
        baseline()
        middle = timeit.default_timer()
        stmt()
        pairs.append((timeit.default_timer() - middle, middle - start))
    return pairs


class Snapshot:
    """A dfgym env's world at one moment, to restore before timing raw physics steps from it:
    its PyBullet state and, on position-controlled arms, the joint references, which a saved
    PyBullet state leaves out (without them the restored arm is driven towards the latest ones)."""

    def __init__(self, env) -> None:
        u = env.unwrapped
        self._world, self._arm = u.world, u.arm
        self._state = u.world.save_state()
        self._references = (u.arm.q_ref.copy(), u.arm.qd_ref.copy()) if u.arm.control_mode == "position" else None

    def restore(self) -> None:
        self._world.restore_state(self._state)
        if self._references is not None:
            self._arm.apply_reference(*self._references)
