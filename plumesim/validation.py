"""The shared validation helpers of every config: ConfigError, the @config decorator, check_*.

Every configurable part of plumesim is described by a ``@config`` dataclass whose
field docstrings (the string under each field) give the meaning and the unit. A config validates itself when it
is built, so an invalid one never exists; ``validate()`` raises :class:`ConfigError`
naming the field, the offending value and what is allowed.

Conventions (docs/design.md, "Configuration"): SI units, angles in radians inside the code; a field that a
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
    "check_seed_argument",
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

    Args:
        field: the field's dotted name (``PlumeConfig.release_rate``).
        value: the value refused.
        allowed: what is allowed, in words (``must be > 0``).
    """

    def __init__(self, field: str, value: Any, allowed: str):
        self.field = field
        """The field's dotted name (``PlumeConfig.release_rate``)."""
        self.value = value
        """The value refused."""
        self.allowed = allowed
        """What is allowed, in words (``must be > 0``)."""
        super().__init__(f"{field} = {short_repr(value)}: {allowed}")


def short_repr(value: Any) -> str:
    """``repr(value)`` for a message: a long one cut to its first and last 40 characters.

    Args:
        value: anything.

    Returns:
        The text.
    """
    try:
        text = repr(value)
    except ValueError:  # an integer of more digits than Python converts
        text = f"<an integer of more than {sys.get_int_max_str_digits()} digits>"
    return text if len(text) <= 100 else f"{text[:40]}...{text[-40:]} ({len(text)} characters)"


_ASCII_INTEGER = re.compile(r"[+-]?[0-9]+")
_ASCII_DECIMAL = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?|[+-]?(nan|inf|infinity)", re.IGNORECASE)


def ascii_number(text: str, kind: type = float):
    """A number written in ASCII decimal digits only: ``12``, ``-0.5``, ``1e3``.

    For a float ``nan`` and ``inf`` are taken too (bounds then refuse them).

    Args:
        text: the number as written.
        kind: ``int`` or ``float``.

    Returns:
        The number.

    Raises:
        ValueError: anything else that Python would take: other scripts' digits (``٣``,
            full-width ``３``), ``1_000``, surrounding spaces.
    """
    if not isinstance(text, str) or not (_ASCII_INTEGER if kind is int else _ASCII_DECIMAL).fullmatch(text):
        raise ValueError(f"{text!r} is not an ASCII decimal number")
    return kind(text)


def config(cls):
    """Make a class a config: a frozen, keyword-only dataclass that validates itself on creation.

    The class defines ``validate(self)``; it is called from ``__post_init__``, so an invalid
    config never exists (docs/design.md, "Configuration").

    Args:
        cls: the class, its fields annotated, each with a docstring under it.

    Returns:
        The dataclass.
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
    """The dotted name of a field, for a message.

    Args:
        owner: the config, or the name of what holds the field.
        field: the field's name.

    Returns:
        ``Owner.field``.
    """
    cls = owner if isinstance(owner, str) else type(owner).__name__
    return f"{cls}.{field}"


def check_finite(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is a finite real number.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field_name(owner, field), value, "must be a real number")
    if not math.isfinite(float(value)):
        raise ConfigError(field_name(owner, field), value, "must be finite")


FEW = 8
"""Arrays of at most this many numbers :func:`all_finite` tests as plain floats."""


def all_finite(values: np.ndarray) -> bool:
    """Whether every number of a float array is finite, as ``np.isfinite(values).all()``.

    A few numbers (a sensor pair's points, an action) are tested as plain floats, several times
    faster than the array test.

    Args:
        values: a float array.

    Returns:
        True when every number is finite.
    """
    if values.size <= FEW:
        return all(map(math.isfinite, values.ravel().tolist()))
    return bool(np.isfinite(values).all())


def check_positive(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is finite and > 0.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
    check_finite(owner, field, value)
    if not value > 0:
        raise ConfigError(field_name(owner, field), value, "must be > 0")


def check_bool(owner: Any, field: str, value: Any) -> None:
    """Raise unless ``value`` is True or False (not 0, 1 or a string).

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
    if not isinstance(value, bool):
        raise ConfigError(field_name(owner, field), value, "must be True or False")


def check_nonnegative(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is finite and >= 0.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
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
    """Raise unless ``low <= value <= high`` (open ends where asked).

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.
        low: the lower bound; None for none.
        high: the upper bound; None for none.
        low_open: exclude ``low`` itself.
        high_open: exclude ``high`` itself.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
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
    """Raise unless ``value`` is an integer in ``[low, high]``.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.
        low: the lower bound; None for none.
        high: the upper bound; None for none.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(field_name(owner, field), value, "must be an integer")
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else str(low)
        hi = "inf" if high is None else str(high)
        raise ConfigError(field_name(owner, field), value, f"must be an integer in [{lo}, {hi}]")


def check_vector(owner: Any, field: str, value: Iterable[float], length: int, *, nonnegative: bool = False) -> None:
    """Raise unless ``value`` is a sequence of ``length`` finite numbers (>= 0 if asked).

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.
        length: how many numbers.
        nonnegative: each must be >= 0 too.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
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
    """Raise unless ``value`` is an integer seed in ``[0, SEED_MAX]``.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(field_name(owner, field), value, f"must be an integer seed in [0, {SEED_MAX}]")
    if not 0 <= int(value) <= SEED_MAX:
        raise ConfigError(field_name(owner, field), value, f"must be an integer seed in [0, {SEED_MAX}]")


def check_seed_argument(owner: Any, name: str, value: Any) -> None:
    """Check a seed passed to a function: an integer (a NumPy one too, not a bool) in ``[0, SEED_MAX]``.

    Args:
        owner: the function, named in the error (``"tasks.load"``).
        name: the argument's name (``"seed"``).
        value: the seed.

    Raises:
        TypeError: ``value`` is not an integer.
        ConfigError: ``value`` is outside ``[0, SEED_MAX]``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} = {value!r}: must be an integer seed in [0, {SEED_MAX}]")
    check_seed(owner, name, value)


def check_interval(owner: Any, field: str, value: tuple[float, float]) -> None:
    """Raise unless ``value`` is ``(low, high)`` with finite ``low < high``.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
    check_vector(owner, field, value, 2)
    if not value[0] < value[1]:
        raise ConfigError(field_name(owner, field), value, "must be (low, high) with low < high")


def check_choice(owner: Any, field: str, value: Any, choices: Iterable[Any]) -> None:
    """Raise unless ``value`` is one of ``choices``.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.
        choices: the values allowed.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
    choices = tuple(choices)
    if value not in choices:
        raise ConfigError(field_name(owner, field), value, f"must be one of {', '.join(map(repr, choices))}")


# ---------------------------------------------------------------------------------------
# Fields: current, plume, chemical sensors
# ---------------------------------------------------------------------------------------


def check_pair_tuple(owner: Any, field: str, value: Any, length: int, names: str) -> None:
    """Raise unless ``value`` is ``length`` (low, high) intervals with low < high, one per axis in ``names``.

    Args:
        owner: the config, or the name of what holds the field, named in the error.
        field: the field's name.
        value: the value checked.
        length: how many intervals.
        names: one letter per axis (``"xyz"``), named in the error.

    Raises:
        ConfigError: naming the field, the value and what is allowed.
    """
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
