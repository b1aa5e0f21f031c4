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
