import math

import numpy as np
import pytest

from plumesim.gnc.config import GuidanceConfig
from plumesim.validation import (
    ConfigError,
    check_bool,
    check_choice,
    check_int,
    check_interval,
    check_range,
    check_seed_argument,
    check_vector,
)


def test_config_is_frozen_and_keyword_only():
    cfg = GuidanceConfig(lookahead_m=5.0)
    with pytest.raises(Exception):
        cfg.lookahead_m = 3.0  # frozen
    with pytest.raises(TypeError):
        GuidanceConfig(5.0)  # keyword-only


def test_invalid_value_names_field_value_and_range():
    with pytest.raises(ConfigError, match=r"GuidanceConfig\.lookahead_m = -1\.0: must be > 0"):
        GuidanceConfig(lookahead_m=-1.0)
    with pytest.raises(ConfigError, match=r"GuidanceConfig\.kappa = nan: must be finite"):
        GuidanceConfig(kappa=math.nan)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: check_range("C", "a", 5.0, 0, 1), r"C\.a = 5\.0: must be in \[0, 1\]"),
        (lambda: check_range("C", "a", 0.0, 0, 1, low_open=True), r"C\.a = 0\.0: must be in \(0, 1\]"),
        (lambda: check_int("C", "n", 2.5, 1), r"C\.n = 2\.5: must be an integer"),
        (lambda: check_int("C", "n", 0, 1, 9), r"C\.n = 0: must be an integer in \[1, 9\]"),
        (lambda: check_vector("C", "v", (1, 2), 3), r"C\.v = \(1, 2\): must be 3 real numbers"),
        (lambda: check_vector("C", "v", (1, -2, 3), 3, nonnegative=True), r"must be >= 0 in every component"),
        (lambda: check_interval("C", "r", (3, 1)), r"C\.r = \(3, 1\): must be \(low, high\) with low < high"),
        (lambda: check_choice("C", "m", "x", ("a", "b")), r"C\.m = 'x': must be one of 'a', 'b'"),
        (lambda: check_range("C", "a", True), r"C\.a = True: must be a real number"),
    ],
)
def test_check_helpers_messages(call, message):
    with pytest.raises(ConfigError, match=message):
        call()


def test_all_finite_is_numpys_test():
    """``all_finite`` (plain floats for a few numbers) answers as ``np.isfinite(values).all()`` on every size
    and shape, for NaN, infinities, signed zeros and subnormals anywhere."""
    import numpy as np

    from plumesim.validation import FEW, all_finite

    rng = np.random.default_rng(5)
    specials = [math.nan, math.inf, -math.inf, -0.0, 0.0, 5e-324, -1.7976931348623157e308]
    for size in range(0, 3 * FEW):
        for _ in range(20):
            values = rng.normal(0.0, 100.0, size)
            if size and rng.random() < 0.7:
                values[rng.integers(size)] = specials[rng.integers(len(specials))]
            for shaped in (values, values.reshape(1, size), values.reshape(size, 1)):
                assert all_finite(shaped) is bool(np.isfinite(shaped).all()), shaped
    assert all_finite(np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])) and not all_finite(
        np.array([[1.0, 2.0, 3.0], [4.0, math.nan, 6.0]])
    )


@pytest.mark.parametrize("value", [1, 0, "yes", None, 1.0])
def test_check_bool_takes_only_true_or_false(value):
    with pytest.raises(ConfigError, match=r"GuidanceConfig\.flag = .*: must be True or False"):
        check_bool(GuidanceConfig(), "flag", value)
    check_bool(GuidanceConfig(), "flag", True)
    check_bool(GuidanceConfig(), "flag", False)


@pytest.mark.parametrize(
    "value, error, message",
    [
        (1.5, TypeError, r"seed = 1\.5: must be an integer seed in \[0, 4294967295\]"),
        (True, TypeError, r"seed = True: must be an integer seed"),
        ("3", TypeError, r"seed = '3': must be an integer seed"),
        (-1, ConfigError, r"f\.seed = -1: must be an integer seed in \[0, 4294967295\]"),
        (2**32, ConfigError, r"f\.seed = 4294967296: must be an integer seed"),
    ],
)
def test_a_seed_argument_is_an_integer_in_range(value, error, message):
    with pytest.raises(error, match=message):
        check_seed_argument("f", "seed", value)
    for good in (0, 2**32 - 1, np.int64(7), np.uint32(3)):
        check_seed_argument("f", "seed", good)  # no error
