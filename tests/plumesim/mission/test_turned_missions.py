"""The paper's straight mission turned about the origin, flown by the point vehicle.

A turned scenario turns its area, source, start and current; the planner is briefed with the turned
area and f_dir. Until the first detection the turned mission is the unturned one turned (Find-Plume
reads only the plume frame); the turned plume is another realisation of the same plume (its
particles' random walk is drawn along the world's axes), so after it each mission flies its own,
and both must declare within the success radius.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from plumesim.geometry import rotate_xy, wrap_angle
from plumesim.mission.kinematic import run_kinematic_mission
from plumesim.mission.registry import get_scenario


@pytest.fixture(scope="module")
def unturned():
    return run_kinematic_mission(get_scenario("straight"), "dual", 0)


@pytest.mark.parametrize("angle_deg", [90.0, 225.0])
def test_a_turned_straight_mission_searches_as_the_unturned_one_turned_and_declares(unturned, angle_deg):
    base_summary, base = unturned
    scn = get_scenario("straight").turned(angle_deg)
    assert scn.flow_dir_prior_deg == pytest.approx(math.degrees(wrap_angle(math.radians(angle_deg))))
    summary, rec = run_kinematic_mission(scn, "dual", 0)
    a, b = base.arrays(), rec.arrays()
    search = min(base_summary["t_first_detection_s"], summary["t_first_detection_s"]) - 1.0
    assert search > 100.0  # the search legs ran for over 100 s
    n = int(np.searchsorted(a["time_s"], search))
    turned = np.array([rotate_xy(p, math.radians(angle_deg)) for p in a["position_xy"][:n]])
    np.testing.assert_allclose(b["position_xy"][:n], turned, atol=1e-6)
    assert base_summary["success"] and summary["success"], (base_summary["error_m"], summary["error_m"])
    assert summary["end_reason"] == "declared" and summary["error_m"] < scn.success_radius_m
