"""Argument checks shared by the package: a ValueError that names the argument, or the value."""

from __future__ import annotations

import math

import numpy as np


def real(name: str, value, low: float = 0.0, strict: bool = True) -> float:
    """``value`` as a float; ValueError naming ``name`` unless a finite number (not a string or a
    bool) > ``low`` (>= if not ``strict``)."""
    if isinstance(value, str | bytes | bool):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(number) or number < low or (strict and number == low):
        raise ValueError(f"{name} must be finite and {'>' if strict else '>='} {low:g}, got {value!r}")
    return number


def positive(name: str, value) -> float:
    """``value`` as a float; ValueError naming ``name`` unless finite and > 0."""
    return real(name, value)


def non_negative(name: str, value) -> float:
    """``value`` as a float; ValueError naming ``name`` unless finite and >= 0."""
    return real(name, value, strict=False)


def boolean(name: str, value) -> bool:
    """``value`` itself; ValueError naming ``name`` unless it is True or False."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return value


def offset_scales(value, goal_offset: bool) -> tuple[float, float] | None:
    """``offset_scales`` of :class:`dfgym.wrappers.AgentObservation`: None, or two positive
    finite numbers (m, rad), which only a ``goal_offset`` observation takes."""
    if value is None:
        return None
    if isinstance(value, str | bytes) or np.ndim(value) != 1 or len(value) != 2:
        raise ValueError(f"offset_scales must be two numbers (position m, rotation rad), got {value!r}")
    scales = tuple(positive(f"offset_scales[{i}]", v) for i, v in enumerate(value))
    if not goal_offset:
        raise ValueError("offset_scales needs goal_offset = true (it sizes the goal offset)")
    return scales


def fraction(name: str, value) -> float:
    """``value`` as a float; ValueError naming ``name`` unless a number (not a bool) in (0, 1]."""
    number = positive(name, value)
    if number > 1.0:
        raise ValueError(f"{name} must be a fraction in (0, 1], got {value!r}")
    return number


def integer(name: str, value, low: int) -> int:
    """``value`` as an int; ValueError naming ``name`` unless an integer (not a bool) >= ``low``."""
    if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            or value != int(value) or value < low):
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)
