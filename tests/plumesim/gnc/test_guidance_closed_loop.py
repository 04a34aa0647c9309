"""ILOS guidance + autopilots on the MuJoCo REMUS 100 in a 0.5 m/s cross current (docs/guide/vehicle.md, "Guidance and autopilots")."""

import math

import numpy as np

from plumesim.geometry import wrap_angle
from plumesim.gnc.control import Autopilot
from plumesim.gnc.guidance import LineCommand, LineOfSightGuidance, PolygonCommand
from plumesim.vehicle.remus100 import Remus100Sim


def _follow(sim, command, seconds):
    ap, g = Autopilot(), LineOfSightGuidance()
    g.set_command(command)
    rows = []
    for _ in range(int(round(seconds / 0.1))):
        n = sim.nav()
        out = g.update(n.position_xyz[:2], 0.1, n.heading_rad)
        sim.step(ap.update(n, out.speed_ref_mps, out.heading_ref_rad, out.depth_ref_m, 0.1).as_ctrl())
        rows.append((out.cross_track_m, n.course_rad, n.heading_rad, n.depth_m, out.laps))
    return np.array(rows)


def test_line_in_a_cross_current():
    direction = math.radians(30.0)
    # 0.5 m/s from the line's right, across it
    current = 0.5 * np.array([-math.sin(direction), math.cos(direction), 0.0])
    sim = Remus100Sim(current=current)
    sim.reset(position=(0.0, -30.0, -10.0), heading_rad=math.radians(90.0), speed_mps=2.0)
    h = _follow(sim, LineCommand(start_xy=(0.0, 0.0), direction_rad=direction, speed_mps=2.0, depth_m=10.0), 240.0)
    steady = h[-600:]  # the last 60 s
    assert np.abs(steady[:, 0]).max() < 0.5
    assert np.degrees(np.abs(wrap_angle(steady[:, 1] - direction))).max() < 2.0
    crab = np.degrees(np.mean(wrap_angle(steady[:, 2] - direction)))
    assert crab < -10.0  # heads into the current (to its right): asin(0.5 / 2) = 14.5 deg
    assert np.abs(steady[:, 3] - 10.0).max() < 0.5


def test_reacquire_rectangle_laps():
    sim = Remus100Sim(current=np.array([0.2, 0.0, 0.0]))
    sim.reset(position=(0.0, 0.0, -10.0), heading_rad=0.0, speed_mps=2.0)
    square = PolygonCommand(vertices_xy=((0, 0), (60, 0), (60, 40), (0, 40)), speed_mps=2.0, depth_m=10.0)
    h = _follow(sim, square, 200.0)
    assert h[-1, 4] >= 1
    assert np.abs(h[:, 3] - 10.0).max() < 1.0
