"""Declared scene parameters: name, SI default, unit, allowed range, meaning.

Every value a user can set is a :class:`Param`.  Parsing and checking happen here, so a
bad value fails with one line naming the parameter, the value, the allowed range and the
unit (:class:`ParameterError`), never deep inside the physics.
"""
from __future__ import annotations

import math
import re
from dataclasses import field
from typing import Any

from stokes_cradle.forces.errors import ParameterError, UsageError  # noqa: F401  (re-exported)
from stokes_cradle.scenes.records import frozen_record

#: the number syntax a user may type: ASCII digits, an optional sign, point and exponent
#: (Python's float() also takes fullwidth and other Unicode digits and "1_0"; we do not)
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: words for the non-finite values, recognised only to say "not a finite number"
_NON_FINITE = ("inf", "+inf", "-inf", "infinity", "+infinity", "-infinity", "nan", "+nan", "-nan")
#: longest echo of a user's value in a message (longer values are cut, their length said)
SHOWN_CHARS = 40


def shown(value: Any, limit: int = SHOWN_CHARS) -> str:
    """``value`` as text for a one-line message, cut to ``limit`` characters (with its
    length said) so a pasted 20,000-character value does not flood the terminal."""
    text = str(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


def parse_number(value: Any) -> float:
    """A user's number: a Python int/float as is, a string only in plain ASCII decimal
    syntax (``12``, ``-1.5e-3``, ``.5``); ``inf``/``nan`` come back non-finite so the caller
    can say so.  Raises ValueError for anything else (fullwidth digits, ``1_0``, ``0x10``,
    empty)."""
    if isinstance(value, bool):
        raise ValueError("a boolean is not a number")
    if isinstance(value, (int, float)):
        return float(value)
    if hasattr(value, "dtype") and getattr(value, "shape", None) == ():  # numpy scalar
        return float(value)
    text = str(value).strip()
    if _NUMBER.fullmatch(text):
        return float(text)
    if text.lower() in _NON_FINITE:
        return float(text.lower().replace("infinity", "inf"))
    raise ValueError(f"not a number: {text!r}")


@frozen_record
class Param:
    """One scene parameter.

    kind: ``float`` (lo..hi inclusive, either may be None), ``int``, ``choice`` (one of
    ``choices``), ``bool`` (on/off).  ``default`` None means "derived" (e.g. ``e_dry``
    from the material) or "unset" (``St`` when ``v_imp`` is used).
    """

    name: str
    default: Any
    unit: str
    doc: str
    kind: str = "float"
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = field(default_factory=tuple)

    def allowed(self) -> str:
        """The allowed range as text, with the unit."""
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        if self.kind == "bool":
            return "on or off"
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        unit = f" {self.unit}" if self.unit and self.unit != "-" else ""
        return f"{lo} to {hi}{unit}"

    def fail(self, value: Any, why: str = "") -> ParameterError:
        """Build the one-line error for a bad ``value`` of this parameter."""
        extra = f" ({why})" if why else ""
        value = shown(value)
        if self.kind in ("choice", "bool"):
            allowed = f"allowed values: {self.allowed()}"
        else:
            dimensionless = " (dimensionless)" if self.unit in ("", "-") else ""
            allowed = f"allowed range {self.allowed()}{dimensionless}"
        return ParameterError(f"parameter {self.name}={value} is not allowed{extra}: {allowed}", parameter=self.name,
                              value=str(value), allowed=self.allowed(), unit=self.unit or "-")

    def parse(self, value: Any) -> Any:
        """Turn a command-line string (or a Python value) into a checked value."""
        if value is None:
            return None
        if self.kind == "bool":
            if isinstance(value, bool):
                return value
            text = str(value).strip().lower()
            if text in ("on", "true", "1", "yes"):
                return True
            if text in ("off", "false", "0", "no"):
                return False
            raise self.fail(value)
        if self.kind == "choice":
            text = str(value).strip()
            if text not in self.choices:
                raise self.fail(value)
            return text
        try:
            number = parse_number(value)
        except (TypeError, ValueError):
            raise self.fail(value, "not a number") from None
        if not math.isfinite(number):
            raise self.fail(value, "not a finite number")
        if self.kind == "int":
            if number != int(number):
                raise self.fail(value, "not a whole number")
            number = int(number)
        if (self.lo is not None and number < self.lo) or (self.hi is not None and number > self.hi):
            raise self.fail(value)
        return number

    def describe(self) -> dict[str, Any]:
        """A plain record for ``cradle params``."""
        return {
            "name": self.name,
            "default": self.default,
            "unit": self.unit,
            "allowed": self.allowed(),
            "meaning": self.doc,
        }
