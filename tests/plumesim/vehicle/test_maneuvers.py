"""Manoeuvring validation (docs/validation.md, "The vehicle against Prestero"): the MuJoCo REMUS 100 against the NumPy RK4 oracle.

Both run the same laws (written separately here for the oracle) at T = 3.86 N and 6.48 N; the
oracle (tests/oracle/prestero_rk4.py) shares no code with the MuJoCo path's force function.
"""

import importlib.util
import math
from pathlib import Path

import pytest

from plumesim.vehicle.config import VehicleConfig
from plumesim.vehicle.maneuvers import DEFAULT_DURATION_S, maneuver_metrics, run_maneuver

_spec = importlib.util.spec_from_file_location(
    "prestero_rk4", Path(__file__).resolve().parents[3] / "tests" / "oracle" / "prestero_rk4.py"
)
oracle = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(oracle)

FIN = math.radians(15.0)


def _clip(x):
    return max(-FIN, min(FIN, x))


def _oracle_record(kind, thrust_n, rudder_deg=None, pitch_ref_deg=0.0):
    theta_ref = math.radians(pitch_ref_deg)
    rudder = math.radians(rudder_deg or 0.0)
    state = {"sign": 1.0}

    def law(t, s):
        theta, psi, q, r = s[4], s[5], s[10], s[11]
        delta_s = _clip(2.0 * (theta - theta_ref) + 1.0 * q)
        if kind in ("speed", "dive"):
            delta_r = _clip(1.0 * psi + 1.0 * r)
        elif kind == "turn":
            delta_r = rudder
        else:  # zigzag: +D first (nose to port, psi falls), reversed at -20 and +20 deg
            if state["sign"] > 0 and psi <= -math.radians(20):
                state["sign"] = -1.0
            elif state["sign"] < 0 and psi >= math.radians(20):
                state["sign"] = 1.0
            delta_r = state["sign"] * rudder
        return delta_r, delta_s

    return oracle.PresteroOracle(fin_time_constant_s=0.1).simulate(law, thrust_n, DEFAULT_DURATION_S[kind])


def _both(kind, thrust_n, rudder_deg=None, pitch_ref_deg=None):
    mj = maneuver_metrics(kind, run_maneuver(kind, thrust_n, rudder_deg=rudder_deg, pitch_ref_deg=pitch_ref_deg))
    ref = maneuver_metrics(kind, _oracle_record(kind, thrust_n, rudder_deg, pitch_ref_deg or 0.0))
    return mj, ref


THRUSTS = [3.86, 6.48]


@pytest.mark.parametrize("thrust_n", THRUSTS)
def test_speed(thrust_n):
    mj, ref = _both("speed", thrust_n)
    assert mj["speed_mps"] == pytest.approx(ref["speed_mps"], rel=0.02)
    # the trial really cruises: near sqrt(T / 1.62), less the drag of the trim fins
    assert 0.85 * math.sqrt(thrust_n / 1.62) < mj["speed_mps"] < 1.01 * math.sqrt(thrust_n / 1.62)


@pytest.mark.parametrize("thrust_n", THRUSTS)
@pytest.mark.parametrize("rudder_deg", [5.0, 10.0, 15.0])
def test_turn(thrust_n, rudder_deg):
    mj, ref = _both("turn", thrust_n, rudder_deg=rudder_deg)
    assert mj["yaw_rate_deg_s"] == pytest.approx(ref["yaw_rate_deg_s"], rel=0.10)
    assert mj["turn_diameter_m"] == pytest.approx(ref["turn_diameter_m"], rel=0.10)
    assert abs(mj["drift_angle_deg"] - ref["drift_angle_deg"]) < 2.0
    assert mj["yaw_rate_deg_s"] > 3.0  # a real turn, not a straight run


@pytest.mark.parametrize("thrust_n", THRUSTS)
def test_zigzag(thrust_n):
    mj, ref = _both("zigzag", thrust_n, rudder_deg=20.0)
    assert ref["overshoot_deg"] > 2.0
    assert mj["overshoot_deg"] == pytest.approx(ref["overshoot_deg"], rel=0.15)


@pytest.mark.parametrize("thrust_n", THRUSTS)
@pytest.mark.parametrize("pitch_ref_deg", [-10.0, 10.0])
def test_dive(thrust_n, pitch_ref_deg):
    mj, ref = _both("dive", thrust_n, pitch_ref_deg=pitch_ref_deg)
    for key in ("stern_plane_deg", "pitch_deg", "depth_rate_mps"):
        assert mj[key] == pytest.approx(ref[key], rel=0.15), key
    # nose down dives (depth rate > 0 downwards), nose up climbs
    assert math.copysign(1.0, mj["depth_rate_mps"]) == -math.copysign(1.0, pitch_ref_deg)


@pytest.mark.parametrize(
    "kind, kwargs, keys",
    [
        ("turn", {"rudder_deg": 10.0}, ("yaw_rate_deg_s", "turn_diameter_m")),
        ("zigzag", {"rudder_deg": 20.0}, ("overshoot_deg",)),
        ("dive", {"pitch_ref_deg": -10.0}, ("stern_plane_deg", "pitch_deg", "depth_rate_mps")),
    ],
)
def test_a_physics_step_of_0_02_s_stays_within_3_percent_of_the_oracle(kind, kwargs, keys):
    """Half the substeps (``VehicleConfig.timestep_s`` 0.02, 5 a control step): the fins' servo (about 60
    rad/s, its damping implicit) and the roll mode are still followed (assets/remus100/README.md, "Time step")."""
    coarse = maneuver_metrics(kind, run_maneuver(kind, 3.86, config=VehicleConfig(timestep_s=0.02), **kwargs))
    ref = maneuver_metrics(kind, _oracle_record(kind, 3.86, kwargs.get("rudder_deg"), kwargs.get("pitch_ref_deg", 0.0)))
    for key in keys:
        assert coarse[key] == pytest.approx(ref[key], rel=0.03), key
