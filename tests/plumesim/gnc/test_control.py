"""Autopilot targets on the MuJoCo REMUS 100 (vehicle issue, section 4) and the command conventions."""

import math

import numpy as np
import pytest

from plumesim.geometry import wrap_angle
from plumesim.gnc.config import AutopilotConfig
from plumesim.gnc.control import Autopilot
from plumesim.vehicle.config import VehicleConfig
from plumesim.vehicle.remus100 import Remus100Sim
from plumesim.vehicle.state import NavState

DT = 0.1


def _fly(sim, ap, seconds, heading_ref, depth_ref=10.0, speed_ref=2.0):
    rows = []
    for k in range(int(round(seconds / DT))):
        ref = heading_ref(k * DT) if callable(heading_ref) else heading_ref
        cmd = ap.update(sim.nav(), speed_ref, ref, depth_ref, DT)
        sim.step(cmd.as_ctrl())
        n = sim.nav()
        rows.append((sim.time, n.heading_rad, n.speed_mps, n.depth_m, n.roll_rad, cmd.rudder_rad, cmd.stern_planes_rad))
    return np.array(rows)


def test_speed_holds_2_mps():
    sim, ap = Remus100Sim(), Autopilot()
    sim.reset(speed_mps=0.5)
    h = _fly(sim, ap, 60.0, 0.0)
    assert np.all(np.abs(h[h[:, 0] > 30.0, 2] - 2.0) < 0.1)


def test_heading_step_90_deg_settles_within_20_s_overshoot_under_10_deg():
    sim, ap = Remus100Sim(), Autopilot()
    sim.reset(speed_mps=2.0)
    _fly(sim, ap, 10.0, 0.0)
    h = _fly(sim, ap, 40.0, math.pi / 2)
    err = np.degrees(wrap_angle(h[:, 1] - math.pi / 2))
    assert err.max() < 10.0  # overshoot past +90 deg
    t_step = h[0, 0] - DT
    outside = np.nonzero(np.abs(err) > 2.0)[0]
    assert h[outside[-1], 0] - t_step < 20.0  # settled within 2 deg
    assert np.all(np.abs(h[:, 5]) <= math.radians(15.0) + 1e-12)  # fin limit respected


def test_depth_within_half_a_metre_during_repeated_turns():
    sim, ap = Remus100Sim(), Autopilot()
    sim.reset(speed_mps=2.0)
    h = _fly(sim, ap, 150.0, lambda t: math.radians(60.0) * (1 if int(t / 15.0) % 2 else -1))
    assert np.ptp(np.unwrap(h[:, 1])) > math.radians(100)  # it really turned, back and forth
    assert np.all(np.abs(h[h[:, 0] > 10.0, 3] - 10.0) < 0.5)


def test_depth_change_and_anti_windup():
    sim, ap = Remus100Sim(), Autopilot()
    sim.reset(speed_mps=2.0)
    h = _fly(sim, ap, 90.0, 0.0, depth_ref=20.0)
    assert np.all(np.abs(h[h[:, 0] > 60.0, 3] - 20.0) < 0.3)
    # the pitch-loop integrator stayed bounded while the depth error saturated the pitch reference
    assert abs(ap._depth_int) * ap.config.depth_ki <= ap.config.depth_integral_limit_rad + 1e-12


def _nav(**kw):
    base = dict(position_xyz=np.zeros(3), heading_rad=0.0, pitch_rad=0.0, roll_rad=0.0, depth_m=10.0, speed_mps=2.0,
                yaw_rate_rad_s=0.0, pitch_rate_rad_s=0.0, course_rad=0.0, ground_speed_mps=2.0)  # fmt: skip
    base.update(kw)
    return NavState(**base)


def test_command_signs_units_and_limits():
    ap = Autopilot()
    veh = VehicleConfig()
    cmd = ap.update(_nav(), 2.0, math.radians(30), 10.0, DT)  # turn to port (CCW): positive delta_r
    assert cmd.rudder_rad == pytest.approx(math.radians(15.0))
    assert cmd.rudder == pytest.approx(15.0 / veh.max_fin_deg)
    assert cmd.thrust_n == pytest.approx(1.62 * 4.0)  # zero speed error: the drag feed-forward only
    assert cmd.propeller == pytest.approx(cmd.thrust_n / veh.max_thrust_n)
    cmd = ap.update(_nav(depth_m=5.0), 2.0, 0.0, 10.0, DT)  # too shallow: nose down -> positive delta_s
    assert cmd.stern_planes_rad > 0
    np.testing.assert_allclose(cmd.as_ctrl(), [cmd.propeller, cmd.rudder, cmd.stern_planes])
    cmd = ap.update(_nav(speed_mps=0.0), 5.0, 0.0, 10.0, DT)
    assert cmd.propeller == pytest.approx(1.0)  # thrust limit
    with pytest.raises(ValueError, match="fin_limit_deg = 25.0: must be <= VehicleConfig.max_fin_deg = 20.0"):
        Autopilot(AutopilotConfig(fin_limit_deg=25.0))


@pytest.mark.parametrize("limit_deg_s", [None, 12.0])
def test_turn_rate_limit_keeps_the_cruise_speed_through_a_u_turn(limit_deg_s):
    sim, ap = Remus100Sim(), Autopilot(AutopilotConfig(max_turn_rate_deg_s=limit_deg_s))
    sim.reset(speed_mps=2.0)
    _fly(sim, ap, 5.0, 0.0)
    rates, speeds = [], []
    for _ in range(250):  # a 180 deg heading step, 25 s
        cmd = ap.update(sim.nav(), 2.0, math.pi * 0.999, 10.0, DT)
        sim.step(cmd.as_ctrl())
        rates.append(abs(sim.nav().yaw_rate_rad_s))
        speeds.append(sim.nav().speed_mps)
    assert abs(math.degrees(wrap_angle(sim.nav().heading_rad - math.pi))) < 2.0
    if limit_deg_s is None:
        # unlimited, the Prestero REMUS whips round at > 20 deg/s and sheds a quarter of its speed
        assert math.degrees(max(rates)) > 20.0 and min(speeds) < 1.6
    else:
        assert math.degrees(max(rates)) < limit_deg_s + 3.0 and min(speeds) > 1.85


def test_turn_rate_limit_is_validated():
    with pytest.raises(ValueError, match=r"AutopilotConfig\.max_turn_rate_deg_s = -1\.0: must be in \(0, 360\]"):
        AutopilotConfig(max_turn_rate_deg_s=-1.0)


@pytest.mark.parametrize(
    ("config", "name", "bad", "bound", "match"),
    [
        ("autopilot", "heading_kp", 1e300, 1200.0, r"AutopilotConfig\.heading_kp = 1e\+300: must be in \[0, 1200\]"),
        ("autopilot", "speed_ki", 2001.0, 2000.0, r"AutopilotConfig\.speed_ki = 2001\.0: must be in \[0, 2000\]"),
        ("autopilot", "pitch_kd", float("inf"), 1000.0, r"AutopilotConfig\.pitch_kd = inf: must be finite"),
        (
            "autopilot",
            "heading_integral_limit_rad",
            4.0,
            math.pi,
            r"heading_integral_limit_rad = 4\.0: must be in \[0, 3\.14159\]",
        ),
        ("guidance", "kappa", 1e300, 600.0, r"GuidanceConfig\.kappa = 1e\+300: must be in \[0, 600\]"),
    ],
)
def test_gains_have_an_upper_bound_that_means_something(config, name, bad, bound, match):
    from plumesim.gnc.config import GuidanceConfig

    cls = AutopilotConfig if config == "autopilot" else GuidanceConfig
    with pytest.raises(ValueError, match=match):
        cls(**{name: bad})
    assert getattr(cls(**{name: bound}), name) == bound  # the bound itself is taken


def test_clip_is_min_of_max_bit_for_bit(rng):
    # The autopilots' clip in two comparisons: min(max(x, -bound), bound)'s result, signs of zero and NaN included.
    from plumesim.gnc.control import _clip

    specials = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, -1e-300]
    xs = [*specials, *rng.normal(size=2000).tolist(), *(rng.normal(size=200) * 1e6).tolist()]
    for bound in (0.0, 0.26, 1.0, 10.7, math.inf):
        for x in xs:
            got, want = _clip(x, bound), min(max(x, -bound), bound)
            assert np.array(got).tobytes() == np.array(want).tobytes(), (x, bound)
