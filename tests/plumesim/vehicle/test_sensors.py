"""The chemical sensor pair: geometry, sensing volume, rate, noise, threshold, saturation, determinism, errors."""

import math

import numpy as np
import pytest

from plumesim.fields.config import PlumeConfig
from plumesim.fields.flow import UniformFlow
from plumesim.fields.plume import LagrangianPlume
from plumesim.validation import ConfigError
from plumesim.vehicle.config import SensorConfig
from plumesim.vehicle.sensors import ChemicalSensorPair, SensorReading, sensor_point_floats, sensor_points

MASS_G = 0.2  # 2 g/s over 10 particles/s


@pytest.fixture
def plume():
    p = LagrangianPlume(PlumeConfig(release_rate=10.0, source_strength_gps=2.0, query_radius_m=0.5), UniformFlow(), seed=0)
    # three particles around the left sensor's spot, one around the right's
    p.set_particles([[100.0, 1.0, -10.0], [100.1, 1.05, -10.0], [99.9, 1.1, -10.0], [100.0, -1.0, -10.0]])
    return p


def test_sensor_points_sit_on_the_nose_left_and_right():
    cfg = SensorConfig(separation_m=0.2, nose_offset_m=0.6)
    pts = sensor_points([10.0, 5.0, -10.0], math.pi / 2, cfg)  # heading +y: left is -x
    np.testing.assert_allclose(pts, [[9.9, 5.6, -10.0], [10.1, 5.6, -10.0]], atol=1e-12)
    assert np.linalg.norm(pts[0] - pts[1]) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="must be 3 finite numbers"):
        sensor_points([0.0, 0.0], 0.0)


def test_readings_are_the_plume_concentration_in_the_sensing_volume(plume):
    pair = ChemicalSensorPair(SensorConfig(), plume, seed=1)
    r = pair.sample([[100.0, 1.0, -10.0], [100.0, -1.0, -10.0]], t=0.0)
    volume = 4 / 3 * math.pi * 0.5**3  # the plume's query radius
    assert r.left == pytest.approx(3 * MASS_G / volume)
    assert r.right == pytest.approx(1 * MASS_G / volume)
    assert r.left_detected and r.right_detected and r.detected
    small = ChemicalSensorPair(SensorConfig(sensing_radius_m=0.12), plume, seed=1)
    r = small.sample([[100.0, 1.0, -10.0], [100.0, -1.0, -10.0]], t=0.0)
    v_small = 4 / 3 * math.pi * 0.12**3  # the third particle, 0.14 m away, is outside
    assert (r.left, r.right) == (pytest.approx(2 * MASS_G / v_small), pytest.approx(1 * MASS_G / v_small))


def test_threshold_and_saturation_shape_the_reading(plume):
    volume = 4 / 3 * math.pi * 0.5**3
    one = MASS_G / volume
    pair = ChemicalSensorPair(SensorConfig(threshold_gpm3=1.5 * one, saturation_gpm3=2.8 * one), plume, seed=1)
    r = pair.sample([[100.0, 1.0, -10.0], [100.0, -1.0, -10.0]], t=0.0)
    assert r.left == pytest.approx(2.8 * one) and r.left_detected  # three particles saturate
    assert r.right == pytest.approx(one) and not r.right_detected  # one is below the threshold
    r = pair.sample([[300.0, 0.0, -10.0], [300.0, 0.2, -10.0]], t=0.1)
    assert (r.left, r.right, r.detected) == (0.0, 0.0, False)


def test_noise_is_additive_gaussian_clipped_at_zero_and_seeded(plume):
    cfg = SensorConfig(noise_std_gpm3=0.5)
    far = [[300.0, 0.0, -10.0], [300.0, 0.2, -10.0]]
    a = ChemicalSensorPair(cfg, plume, seed=7)
    b = ChemicalSensorPair(cfg, plume, seed=7)
    ra = np.array([[a.sample(far, t).left, a.sample(far, t).right] for t in range(4000)])
    rb = np.array([[b.sample(far, t).left, b.sample(far, t).right] for t in range(4000)])
    np.testing.assert_array_equal(ra, rb)
    assert ra.min() == 0.0
    assert np.mean(ra == 0.0) == pytest.approx(0.5, abs=0.02)  # half of zero-mean noise is clipped
    # the positive half is |N(0, 0.5)|: mean 0.5 * sqrt(2 / pi)
    assert ra[ra > 0].mean() == pytest.approx(0.5 * math.sqrt(2 / math.pi), rel=0.05)
    c = ChemicalSensorPair(cfg, plume, seed=8)
    assert c.sample(far, 0.0) != a.sample(far, 0.0)


def test_the_pair_samples_at_its_rate_and_holds_in_between(plume):
    pair = ChemicalSensorPair(SensorConfig(rate_hz=10.0, noise_std_gpm3=1.0), plume, seed=3)
    pts = [[100.0, 1.0, -10.0], [100.0, -1.0, -10.0]]
    times = np.arange(0.0, 1.0 - 1e-9, 0.02) + 5.0  # a 50 Hz host
    readings = [pair.update(t, pts) for t in times]
    sample_times = sorted({r.time for r in readings})
    np.testing.assert_allclose(sample_times, 5.0 + 0.1 * np.arange(10), atol=1e-9)
    assert readings[1] is readings[0] and readings[5] is not readings[0]
    assert isinstance(readings[-1], SensorReading)
    pair.reset(np.random.default_rng(0))
    assert pair.last is None and pair.update(9.0, pts).time == 9.0


def test_sensor_pair_rejects_bad_arguments(plume):
    with pytest.raises(TypeError, match="must have sample\\(points\\)"):
        ChemicalSensorPair(SensorConfig(), object())
    pair = ChemicalSensorPair(SensorConfig(), plume)
    with pytest.raises(ValueError, match=r"expected \(2, 3\)"):
        pair.sample([[0.0, 0.0, 0.0]], t=0.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(rate_hz=0.0), r"SensorConfig\.rate_hz = 0\.0: must be > 0"),
        (dict(separation_m=-0.2), r"SensorConfig\.separation_m = -0\.2: must be in \[0\.01, 2\]"),
        # the MJCF sites' limit too (VehicleConfig.sensor_separation_m): one range, SENSOR_SEPARATION_RANGE_M
        (dict(separation_m=3.0), r"SensorConfig\.separation_m = 3\.0: must be in \[0\.01, 2\]"),
        (dict(nose_offset_m=math.inf), r"SensorConfig\.nose_offset_m = inf: must be finite"),
        (dict(sensing_radius_m=0.0), r"SensorConfig\.sensing_radius_m = 0\.0: must be > 0"),
        (dict(threshold_gpm3=-1.0), r"SensorConfig\.threshold_gpm3 = -1\.0: must be >= 0"),
        (dict(noise_std_gpm3=-0.1), r"SensorConfig\.noise_std_gpm3 = -0\.1: must be >= 0"),
        (dict(saturation_gpm3=0.0), r"SensorConfig\.saturation_gpm3 = 0\.0: must be > 0"),
        (dict(threshold_gpm3=2.0, saturation_gpm3=1.0), r"SensorConfig\.saturation_gpm3 = 1\.0: must be > threshold_gpm3 = 2\.0"),
    ],
)
def test_sensor_config_errors_name_field_value_and_range(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        SensorConfig(**kwargs)


def test_sensor_defaults_are_the_papers():
    cfg = SensorConfig()
    assert (cfg.rate_hz, cfg.separation_m) == (10.0, 0.2)


def test_sensor_points_are_the_array_formula_bit_for_bit():
    # nose = p + offset (c, s, 0), left = separation / 2 (-s, c, 0): computed in floats, the same numbers.
    rng = np.random.default_rng(3)
    for cfg in (SensorConfig(), SensorConfig(separation_m=0.05, nose_offset_m=0.3)):
        for _ in range(500):
            p = np.array([rng.normal(0, 300), rng.normal(0, 300), rng.choice([-10.0, 0.0, -0.0, rng.normal()])])
            h = rng.uniform(-7.0, 7.0)
            c, s = math.cos(h), math.sin(h)
            nose = p + cfg.nose_offset_m * np.array([c, s, 0.0])
            left = 0.5 * cfg.separation_m * np.array([-s, c, 0.0])
            want = np.stack([nose + left, nose - left])
            assert sensor_points(p, h, cfg).tobytes() == want.tobytes(), (p, h)
            floats = sensor_point_floats(p, h, cfg)  # what the policy reads: plain floats, the same numbers
            assert all(type(v) is float for row in floats for v in row)
            assert np.array(floats).tobytes() == want.tobytes(), (p, h)
    with pytest.raises(ValueError, match="must be 3 finite numbers"):
        sensor_points([0.0, math.inf, 0.0], 0.0)


def test_the_float_clip_is_numpys_clip_bit_for_bit():
    """The pair clips each reading as a float (no array per sample): the same bits as ``np.clip`` on the
    pair's array, for signed zeros, NaN, infinities, values at and across both bounds."""
    from plumesim.vehicle.sensors import _clip

    values = [-0.0, 0.0, 5e-324, -5e-324, 1e-9, -1e-9, 0.02, 10.0, 9.999999999, 10.000000001, math.inf, -math.inf, math.nan, 3.5]
    for high in (math.inf, 10.0, 0.0):
        for a in values:
            for b in values:
                want = np.clip(np.array([a, b]), 0.0, high)
                got = np.array([_clip(a, 0.0, high), _clip(b, 0.0, high)])
                np.testing.assert_array_equal(got.view(np.uint64), want.view(np.uint64))


def test_readings_are_the_array_arithmetics_bit_for_bit(seed):
    """Noise added and clipped per float: the readings of a noisy, saturating pair are those of the
    array arithmetic it replaced (values + std * standard_normal(2), then np.clip), sample by sample."""
    cfg = SensorConfig(noise_std_gpm3=0.3, saturation_gpm3=0.8, threshold_gpm3=0.1)
    plume = LagrangianPlume(PlumeConfig(release_rate=200.0), UniformFlow(), seed=seed)
    plume.spin_up(100.0)
    pair = ChemicalSensorPair(cfg, plume, seed=seed)
    rng = np.random.default_rng(seed)
    clipped = detections = 0
    for k in range(400):
        pts = sensor_points((55.0 + 0.1 * k, 0.5 * math.sin(0.05 * k), -10.0), 0.1 * k, cfg)
        r = pair.sample(pts, 0.1 * k)
        values = np.clip(plume.sample(pts) + cfg.noise_std_gpm3 * rng.standard_normal(2), 0.0, cfg.saturation_gpm3)
        assert (r.left, r.right) == (float(values[0]), float(values[1]))
        np.testing.assert_array_equal(np.array([r.left, r.right]).view(np.uint64), values.view(np.uint64))
        assert (r.left_detected, r.right_detected) == tuple(bool(v) for v in values > cfg.threshold_gpm3)
        clipped += int(np.sum((values == 0.0) | (values == 0.8)))
        detections += r.left_detected
    assert clipped > 20 and detections > 20
