import math

import numpy as np
import pytest

from plumesim.geometry import along_offset, from_local, signed_offset, to_local, wrap_angle


def test_wrap_angle_range_and_values():
    angles = np.linspace(-20, 20, 401)
    wrapped = wrap_angle(angles)
    assert np.all(wrapped >= -math.pi) and np.all(wrapped < math.pi)
    assert np.allclose(np.cos(wrapped), np.cos(angles)) and np.allclose(np.sin(wrapped), np.sin(angles))
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


def test_wrap_angle_never_gives_pi_even_where_the_remainder_rounds_up():
    # The float just below -pi: (a + pi) % 2 pi is within half an ulp of 2 pi, and subtracting pi rounds to pi.
    below = math.nextafter(-math.pi, -math.inf)
    for value in (below, below - 2 * math.pi, below + 4 * math.pi):
        assert -math.pi <= wrap_angle(value) < math.pi, value
        assert -math.pi <= wrap_angle(np.array([value]))[0] < math.pi, value
    assert wrap_angle(below) == -math.pi


def test_local_frame_round_trip_and_axes():
    origin, axis = (10.0, -4.0), math.radians(30)
    pts = np.array([[10 + math.cos(axis), -4 + math.sin(axis)], [10 - math.sin(axis), -4 + math.cos(axis)]])
    local = to_local(pts, origin, axis)
    # one metre along the axis is local +x; one metre to its left (CCW) is local +y
    assert np.allclose(local, [[1, 0], [0, 1]])
    assert np.allclose(from_local(local, origin, axis), pts)


def test_signed_offset_is_positive_on_the_left():
    # A line heading +x: +y is its left (port) side in the z-up, CCW frame.
    assert signed_offset((5.0, 2.0), (0.0, 0.0), 0.0) == pytest.approx(2.0)
    assert signed_offset((5.0, -3.0), (0.0, 0.0), 0.0) == pytest.approx(-3.0)
    # Heading +y: the left side is -x.
    assert signed_offset((-1.0, 5.0), (0.0, 0.0), math.pi / 2) == pytest.approx(1.0)
    assert along_offset((-1.0, 5.0), (0.0, 0.0), math.pi / 2) == pytest.approx(5.0)


def test_wrap_angle_of_a_float_is_the_array_result_bit_for_bit():
    # The float path skips NumPy; it must give the numbers the array path gives (missions are reproducible).
    rng = np.random.default_rng(7)
    edges = [math.pi, -math.pi, 0.0, -0.0, 2 * math.pi, -2 * math.pi, 3 * math.pi, np.nextafter(math.pi, 0), 1e-300, -1e-300]
    angles = np.concatenate([rng.normal(0.0, 4.0, 2000), rng.normal(0.0, 1e6, 500), edges])
    want = wrap_angle(angles)
    for a, w in zip(angles, want):
        for value in (float(a), np.float64(a)):
            got = wrap_angle(value)
            assert type(got) is float and np.float64(got).tobytes() == np.float64(w).tobytes(), (a, got, w)
    assert math.isnan(wrap_angle(math.nan)) and wrap_angle(5) == wrap_angle(5.0)
