"""Shared timing helper of the benchmark scripts."""

from __future__ import annotations

import statistics
import timeit


def median_seconds(stmt, number: int, repeat: int) -> float:
    """Median over ``repeat`` timings of the time per call of ``stmt`` (``number`` calls each)."""
    return statistics.median(timeit.repeat(stmt, number=number, repeat=repeat)) / number
