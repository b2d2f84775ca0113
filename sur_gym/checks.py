"""Checks of the numbers a user sets, at the boundary where they enter.

Every setting is a finite number inside a documented physical range (docs/robustness.md
lists them); an error names the field, the value and the range. :class:`FieldChecks`
gathers the problems of one config so that all of them are reported at once.
"""

from __future__ import annotations

import math
import numbers
from typing import Any


def range_text(low: float | None, high: float | None, low_open: bool = False,
               high_open: bool = False, unit: str = "") -> str:
    """``(0, 2] s``-style text of an interval (None: unbounded on that side)."""
    left = "(-inf" if low is None else f"{'(' if low_open else '['}{low:g}"
    right = "inf)" if high is None else f"{high:g}{')' if high_open else ']'}"
    return f"{left}, {right}" + (f" {unit}" if unit else "")


def is_real(value: Any) -> bool:
    """A real number (Python or numpy), not a bool: ``True`` for a time step is a slip
    (numpy's bool is no ``numbers.Real``; Python's is)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


class FieldChecks:
    """Problems found in one config, each ``"<field>: must be <kind> in <range>, got
    <value>"``."""

    def __init__(self):
        self.problems: list[str] = []

    def add(self, problem: str) -> None:
        self.problems.append(problem)

    def number(self, name: str, value: Any, low: float | None = None,
               high: float | None = None, *, low_open: bool = False, high_open: bool = False,
               unit: str = "", whole: bool = False) -> float:
        """``value`` as a float (an int when ``whole``) if it is a finite real number in
        the range; else the problem is recorded and NaN returned."""
        allowed = range_text(low, high, low_open, high_open, unit)
        kind = "a whole number" if whole else "a finite number"
        if not is_real(value):
            self.add(f"{name}: must be {kind} in {allowed}, got {value!r}")
            return math.nan
        if whole and isinstance(value, numbers.Integral):  # exact: big seeds stay exact
            if (low is not None and value < low) or (high is not None and value > high):
                self.add(f"{name}: must be {kind} in {allowed}, got {value!r}")
                return math.nan
            return int(value)
        try:
            number = float(value)
        except OverflowError:  # an int too large for a float
            number = math.inf
        inside = (math.isfinite(number)
                  and (low is None or (number > low if low_open else number >= low))
                  and (high is None or (number < high if high_open else number <= high)))
        if not inside or (whole and number != int(number)):
            self.add(f"{name}: must be {kind} in {allowed}, got {value!r}")
            return math.nan
        return int(number) if whole else number

    def raise_if_any(self, what: str) -> None:
        if self.problems:
            raise ValueError(f"invalid {what}: " + "; ".join(self.problems))


def whole_number(name: str, value: Any, low: int, high: int) -> int:
    """``value`` as an int in [low, high], or ``ValueError`` naming ``name`` (2.5 robots,
    ``True`` robots and ``"4"`` robots are refused, not rounded)."""
    checks = FieldChecks()
    result = checks.number(name, value, low, high, whole=True)
    if checks.problems:
        raise ValueError(checks.problems[0])
    return int(result)
