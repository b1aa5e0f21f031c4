"""dfgym._checks: every rejection is a ValueError that names the argument."""

import math

import pytest

from dfgym._checks import boolean, integer, non_negative, positive


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 2.5, True, "3", None, 0])
def test_integer_rejects_naming_the_argument(value):
    with pytest.raises(ValueError, match="steps must be an integer >= 1"):
        integer("steps", value, 1)


def test_integer_accepts_integral_numbers():
    assert integer("steps", 3.0, 1) == 3 and isinstance(integer("steps", 3.0, 1), int)


@pytest.mark.parametrize("check, value", [(positive, 0.0), (positive, math.nan), (non_negative, -1e-9),
                                          (non_negative, math.inf), (positive, "x"), (non_negative, None)])
def test_reals_reject_naming_the_argument(check, value):
    with pytest.raises(ValueError, match="^gain must be"):
        check("gain", value)


def test_boolean_rejects_other_truthy_values():
    assert boolean("flag", False) is False
    with pytest.raises(ValueError, match="flag must be true or false"):
        boolean("flag", 1)
