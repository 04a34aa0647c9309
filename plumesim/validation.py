"""The shared validation helpers of every config: ConfigError, the @config decorator, check_*.

Every configurable part of plumesim is described by a ``@config`` dataclass whose
field docstrings (the string under each field) give the meaning and the unit. A config validates itself when it
is built, so an invalid one never exists; ``validate()`` raises :class:`ConfigError`
naming the field, the offending value and what is allowed.

Conventions (DESIGN.md): SI units, angles in radians inside the code; a field that a
user writes in degrees says so in its name (``theta_tr_deg``). The configs live beside the layer they
configure: plumesim/{fields,vehicle,gnc,render,planner}/config.py, each exported by its package.
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
from typing import Any, Iterable

import numpy as np

__all__ = [
    "ConfigError",
    "config",
    "check_finite",
    "all_finite",
    "check_positive",
    "check_nonnegative",
    "check_bool",
    "check_range",
    "check_int",
    "check_vector",
    "check_choice",
    "check_interval",
    "check_seed",
    "check_pair_tuple",
    "field_name",
    "SEED_MAX",
    "MAX_TIME_LIMIT_S",
    "short_repr",
    "ascii_number",
]

SEED_MAX = 2**32 - 1
"""The largest seed: numpy's SeedSequence and the scenario streams take seeds in [0, 2**32 - 1]."""

MAX_TIME_LIMIT_S = 86_400.0
"""The longest mission plumesim flies (``--time-limit-s``, ``Scenario.time_limit_s``): a day, longer
than a REMUS 100's battery lasts; the mission's record grows with every control step, so a limit
without bound is memory without bound."""


class ConfigError(ValueError):
    """An invalid configuration value.

    The message always names the field, the value and what is allowed, e.g.
    ``PlumeConfig.release_rate = -1.0: must be > 0``.
    """

    def __init__(self, field: str, value: Any, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {short_repr(value)}: {allowed}")


def short_repr(value: Any) -> str:
    """``repr(value)`` for a message: a long one cut to its first and last 40 characters."""
    try:
        text = repr(value)
    except ValueError:  # an integer of more digits than Python converts
        text = f"<an integer of more than {sys.get_int_max_str_digits()} digits>"
    return text if len(text) <= 100 else f"{text[:40]}...{text[-40:]} ({len(text)} characters)"


_ASCII_INTEGER = re.compile(r"[+-]?[0-9]+")
_ASCII_DECIMAL = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?|[+-]?(nan|inf|infinity)", re.IGNORECASE)


def ascii_number(text: str, kind: type = float):
    """``text`` as an ``int`` or ``float`` written in ASCII decimal digits only (``12``, ``-0.5``, ``1e3``; for a
    float also ``nan`` and ``inf``, which bounds then refuse); ValueError for anything else that Python
    would take: other scripts' digits (``٣``, full-width ``３``), ``1_000``, surrounding spaces."""
    if not isinstance(text, str) or not (_ASCII_INTEGER if kind is int else _ASCII_DECIMAL).fullmatch(text):
        raise ValueError(f"{text!r} is not an ASCII decimal number")
    return kind(text)


def config(cls):
    """Decorator: a frozen, keyword-only dataclass that validates itself on creation.

    The class defines ``validate(self)``; it is called from ``__post_init__``.
    """
    user_post_init = getattr(cls, "__post_init__", None)

    def __post_init__(self):
        if user_post_init is not None:
            user_post_init(self)
        self.validate()

    cls.__post_init__ = __post_init__
    if not hasattr(cls, "validate"):
        cls.validate = lambda self: None
    return dataclasses.dataclass(frozen=True, kw_only=True)(cls)


def field_name(owner: Any, field: str) -> str:
    cls = owner if isinstance(owner, str) else type(owner).__name__
    return f"{cls}.{field}"


def check_finite(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is a finite real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field_name(owner, field), value, "must be a real number")
    if not math.isfinite(float(value)):
        raise ConfigError(field_name(owner, field), value, "must be finite")


FEW = 8
"""Arrays of at most this many numbers :func:`all_finite` tests as plain floats."""


def all_finite(values: np.ndarray) -> bool:
    """Whether every number of the float array ``values`` is finite (``np.isfinite(values).all()``): for a
    few (a sensor pair's points, an action) on plain floats, several times faster than the array test."""
    if values.size <= FEW:
        return all(map(math.isfinite, values.ravel().tolist()))
    return bool(np.isfinite(values).all())


def check_positive(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is finite and > 0."""
    check_finite(owner, field, value)
    if not value > 0:
        raise ConfigError(field_name(owner, field), value, "must be > 0")


def check_bool(owner: Any, field: str, value: Any) -> None:
    """Raise unless ``value`` is True or False (not 0, 1 or a string)."""
    if not isinstance(value, bool):
        raise ConfigError(field_name(owner, field), value, "must be True or False")


def check_nonnegative(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is finite and >= 0."""
    check_finite(owner, field, value)
    if not value >= 0:
        raise ConfigError(field_name(owner, field), value, "must be >= 0")


def check_range(
    owner: Any,
    field: str,
    value: float,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> None:
    """Raise unless ``low <= value <= high`` (open ends where asked)."""
    check_finite(owner, field, value)
    lo_ok = low is None or (value > low if low_open else value >= low)
    hi_ok = high is None or (value < high if high_open else value <= high)
    if not (lo_ok and hi_ok):
        lb = "(" if low_open else "["
        rb = ")" if high_open else "]"
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise ConfigError(field_name(owner, field), value, f"must be in {lb}{lo}, {hi}{rb}")


def check_int(owner: Any, field: str, value: int, low: int | None = None, high: int | None = None) -> None:
    """Raise unless ``value`` is an integer in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(field_name(owner, field), value, "must be an integer")
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else str(low)
        hi = "inf" if high is None else str(high)
        raise ConfigError(field_name(owner, field), value, f"must be an integer in [{lo}, {hi}]")


def check_vector(owner: Any, field: str, value: Iterable[float], length: int, *, nonnegative: bool = False) -> None:
    """Raise unless ``value`` is a sequence of ``length`` finite numbers (>= 0 if asked)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(field_name(owner, field), value, f"must be {length} real numbers") from None
    if arr.shape != (length,):
        raise ConfigError(field_name(owner, field), value, f"must be {length} real numbers")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field_name(owner, field), value, "must be finite")
    if nonnegative and np.any(arr < 0):
        raise ConfigError(field_name(owner, field), value, "must be >= 0 in every component")


def check_seed(owner: Any, field: str, value: Any) -> None:
    """Raise unless ``value`` is an integer seed in ``[0, SEED_MAX]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(field_name(owner, field), value, f"must be an integer seed in [0, {SEED_MAX}]")
    if not 0 <= int(value) <= SEED_MAX:
        raise ConfigError(field_name(owner, field), value, f"must be an integer seed in [0, {SEED_MAX}]")


def check_interval(owner: Any, field: str, value: tuple[float, float]) -> None:
    """Raise unless ``value`` is ``(low, high)`` with finite ``low < high``."""
    check_vector(owner, field, value, 2)
    if not value[0] < value[1]:
        raise ConfigError(field_name(owner, field), value, "must be (low, high) with low < high")


def check_choice(owner: Any, field: str, value: Any, choices: Iterable[Any]) -> None:
    """Raise unless ``value`` is one of ``choices``."""
    choices = tuple(choices)
    if value not in choices:
        raise ConfigError(field_name(owner, field), value, f"must be one of {', '.join(map(repr, choices))}")


# ---------------------------------------------------------------------------------------
# Fields: current, plume, chemical sensors
# ---------------------------------------------------------------------------------------


def check_pair_tuple(owner: Any, field: str, value: Any, length: int, names: str) -> None:
    """Raise unless ``value`` is ``length`` (low, high) intervals with low < high, one per axis in ``names``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    pattern = ", ".join(f"({a}min, {a}max)" for a in names)
    if arr is None or arr.shape != (length, 2):
        raise ConfigError(field_name(owner, field), value, f"must be ({pattern})")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field_name(owner, field), value, "must be finite")
    for axis, (low, high) in zip(names, arr):
        if not low < high:
            raise ConfigError(field_name(owner, field), value, f"{axis} interval must have low < high")
