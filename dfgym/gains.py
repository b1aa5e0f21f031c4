"""Controller gains proportional to the danger field (section 6)."""

from __future__ import annotations

from dataclasses import dataclass

from dfgym._checks import non_negative


@dataclass(frozen=True)
class FieldGain:
    """A gain proportional to the danger field, as in section 6: ``alpha = factor * SDF`` or
    ``beta = factor * DDF``, SDF and DDF being the totals over the points (``factor >= 0``)."""

    factor: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "factor", non_negative("FieldGain factor", self.factor))


def limit_key(name: str, value) -> tuple[str, object]:
    """The ``max_gains`` key that bounds gain ``name`` set to ``value`` (``name + "_per_field"``
    for a FieldGain) and the size compared with it (the factor, or ``value`` itself)."""
    return (f"{name}_per_field", value.factor) if isinstance(value, FieldGain) else (name, value)
