"""The side convention in a synthetic Gaussian plume: Track-In zigzags ACROSS the centreline.

The plume lies along +x from (50, 0), so its centreline points -x and the vehicle's right
(starboard) side of it is +y. Track-In-to-Right must carry the vehicle to +y and the side test
must see it arrive there (C(S_L) > C(S_R): the port sensor is nearer the centreline), and
symmetrically to -y. With the convention reversed the vehicle would leave the plume at once.
"""

import math

import numpy as np
import pytest

from plumesim.mission.kinematic import KinematicVehicle, KinematicVehicleConfig, fly_mission
from plumesim.mission.log import MissionRecorder
from plumesim.planner import PlannerConfig, make_planner

THRESHOLD = 0.02  # detection threshold on the synthetic concentration (1/m)


def fly(planner, plume, time_limit_s=1200.0):
    vehicle = KinematicVehicle(KinematicVehicleConfig(), position_xy=(500.0, -250.0), heading_rad=math.radians(100), depth_m=10.0)

    def read(t, points):
        c = plume.sample(points)
        return float(c[0]), float(c[1]), bool(c[0] > THRESHOLD), bool(c[1] > THRESHOLD)

    recorder = MissionRecorder(
        task="gaussian", strategy=planner.strategy, seed=None, source_true_xy=(50.0, 0.0), planner_log=planner.log
    )
    current = np.array([0.3, 0.0, 0.0])
    fly_mission(
        planner=planner,
        vehicle=vehicle,
        read_chemicals=read,
        current_at=lambda p: current,
        advance_fields=lambda t, dt: None,
        recorder=recorder,
        measure_flow=lambda v: (float(v[0]), float(v[1])),
        time_limit_s=time_limit_s,
    )
    return recorder


def test_track_in_zigzags_across_the_centreline(gaussian_plume):
    planner = make_planner("dual", PlannerConfig(initial_cl_dir_deg=180.0))
    recorder = fly(planner, gaussian_plume())
    first_loss_s = planner.log.lcdps[0]["time_s"]
    switches = [s for s in planner.log.sub_transitions if s["time_s"] <= first_loss_s]  # tracking up the plume
    assert len(switches) >= 20
    for s in switches:
        y = s["position_xy"][1]
        # Right -> Left happens on the right (+y) of the centreline, Left -> Right on the left.
        assert (y > 0.5) if s["source"] == "right" else (y < -0.5), s
    arrays = recorder.arrays()
    t = arrays["time_s"]
    tracking = (t >= switches[0]["time_s"]) & (t <= first_loss_s)
    y = arrays["position_xy"][tracking, 1]
    # from the first switch to the first loss: near the centreline, within the 9.5 m turning radius
    assert np.max(np.abs(y)) < 7.5
    assert np.count_nonzero(np.diff(np.sign(y)) != 0) >= 20  # and across it, again and again
    summary = recorder.summary()
    # the detectable plume is ~3 m wide at the source and the loops there span the 19 m turning
    # circle: the LCDPs (where the plume is lost) lie downstream of the source by up to a turning
    # radius (9.5 m), so their mean is a few metres downstream (5.9 m measured here).
    assert summary["declared"] and summary["error_m"] < 7.0


def test_the_whole_dual_strategy_with_mapping_declares(gaussian_plume):
    planner = make_planner("dual")
    summary = fly(planner, gaussian_plume()).summary()
    assert summary["declared"] and summary["error_m"] < 4.0  # as above
    sources = [c["source"] for c in planner.log.cl_estimates]
    assert sources[0] == "mapping" and "switch" in sources
    assert set(planner.log.behaviours_used()) >= {"find_plume", "track_in", "track_out", "reacquire", "declare_source", "return"}


@pytest.mark.parametrize("direction_deg", [0.0, 20.0])
def test_the_flow_baseline_declares_in_the_same_plume(gaussian_plume, direction_deg):
    plume = gaussian_plume(direction_rad=math.radians(direction_deg))
    planner = make_planner("flow")
    vehicle_current = 0.3 * np.array([math.cos(plume.direction), math.sin(plume.direction), 0.0])
    vehicle = KinematicVehicle(KinematicVehicleConfig(), position_xy=(500.0, -250.0), heading_rad=math.radians(100), depth_m=10.0)
    recorder = MissionRecorder(task="gaussian", strategy="flow", seed=None, source_true_xy=(50.0, 0.0), planner_log=planner.log)
    fly_mission(
        planner=planner,
        vehicle=vehicle,
        read_chemicals=lambda t, p: (lambda c: (c[0], c[1], c[0] > THRESHOLD, c[1] > THRESHOLD))(plume.sample(p)),
        current_at=lambda p: vehicle_current,
        advance_fields=lambda t, dt: None,
        recorder=recorder,
        measure_flow=lambda v: (float(v[0]), float(v[1])),
        time_limit_s=1500.0,
    )
    summary = recorder.summary()
    assert summary["declared"] and summary["error_m"] < 5.0
