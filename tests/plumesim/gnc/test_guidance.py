"""ILOS guidance on a kinematic point vehicle (the MuJoCo vehicle's checks are in test_vehicle_guidance)."""

import math

import numpy as np
import pytest

from plumesim.geometry import signed_offset, wrap_angle
from plumesim.gnc.guidance import LineCommand, LineOfSightGuidance, PolygonCommand


def _fly(guidance, xy, heading, current, steps, dt=0.1, speed=2.0, max_rate=0.3):
    """Point vehicle with a turn-rate limit; returns the final position, course and outputs."""
    x, y = xy
    out = None
    for _ in range(steps):
        out = guidance.update((x, y), dt, heading)
        err = wrap_angle(out.heading_ref_rad - heading)
        heading += max(-max_rate * dt, min(max_rate * dt, 2.0 * err * dt))
        vx = speed * math.cos(heading) + current[0]
        vy = speed * math.sin(heading) + current[1]
        x, y = x + vx * dt, y + vy * dt
    return (x, y), math.atan2(vy, vx), out


def test_integral_los_cancels_a_cross_current():
    g = LineOfSightGuidance()
    direction = math.radians(20)
    g.set_command(LineCommand(start_xy=(0.0, 0.0), direction_rad=direction))
    # 0.5 m/s current from the line's right: a plain LOS would settle off the line.
    current = 0.5 * np.array([-math.sin(direction), math.cos(direction)])
    _, course, out = _fly(g, (0.0, -40.0), math.radians(90), current, steps=3000)
    assert abs(out.cross_track_m) < 0.05
    assert abs(math.degrees(wrap_angle(course - direction))) < 0.5


def test_proportional_los_leaves_a_steady_offset():
    from plumesim.gnc.config import GuidanceConfig

    g = LineOfSightGuidance(GuidanceConfig(kappa=0.0))
    g.set_command(LineCommand(start_xy=(0.0, 0.0), direction_rad=0.0))
    _, _, out = _fly(g, (0.0, 0.0), 0.0, (0.0, 0.5), steps=3000)
    # steady state: 2 sin(atan(e / 8)) = 0.5  ->  e = 8 tan(asin(0.25)) = 2.07 m to the left
    assert out.cross_track_m == pytest.approx(8 * math.tan(math.asin(0.25)), rel=0.05)


def test_polygon_laps_and_distance():
    g = LineOfSightGuidance()
    square = PolygonCommand(vertices_xy=((0, 0), (40, 0), (40, 40), (0, 40)))
    g.set_command(square)
    (x, y), _, out = _fly(g, (0.0, 0.0), 0.0, (0.0, 0.0), steps=int(2.2 * 160 / 2.0 / 0.1))
    assert out.laps == 2
    assert out.distance_m == pytest.approx(2.2 * 160, rel=0.01)
    assert 0 <= x <= 45 and -5 <= y <= 45


def test_command_validation():
    with pytest.raises(ValueError, match="needs at least 2"):
        PolygonCommand(vertices_xy=((0, 0),))
    with pytest.raises(ValueError, match="must be finite"):
        LineCommand(start_xy=(0, math.inf), direction_rad=0.0)
    with pytest.raises(TypeError, match="LineCommand or a PolygonCommand"):
        LineOfSightGuidance().set_command("north")


def test_a_line_without_a_start_is_anchored_where_the_turn_ends():
    g = LineOfSightGuidance()
    g.set_command(LineCommand(start_xy=(0.0, 0.0), direction_rad=math.radians(80)))
    (x, y), _, _ = _fly(g, (0.0, 0.0), math.radians(80), (0.0, 0.0), steps=50)  # on course, no crab learnt
    reverse = math.radians(260)  # the mapping's reversal: mirrored about the x axis
    reversal_xy = (x, y)
    g.set_command(LineCommand(start_xy=None, direction_rad=reverse))
    heading, anchor, track = math.radians(80), None, []
    for _ in range(600):
        out = g.update((x, y), 0.1, heading)
        if anchor is None and g.line_start_xy is not None:
            anchor = g.line_start_xy
            # anchored at the first step whose heading is within the tolerance of the course
            assert abs(math.degrees(wrap_angle(reverse - heading))) <= g.config.anchor_heading_tolerance_deg
            assert anchor == pytest.approx((x, y))
        if anchor is None:
            # while turning: the course itself (no crab learnt), no cross-track error
            assert out.heading_ref_rad == pytest.approx(reverse - 2 * math.pi) and out.cross_track_m == 0.0
        else:
            track.append((x, y))
        err = wrap_angle(out.heading_ref_rad - heading)
        heading += max(-0.3 * 0.1, min(0.3 * 0.1, 2.0 * err * 0.1))
        x, y = x + 0.2 * math.cos(heading), y + 0.2 * math.sin(heading)
    assert anchor is not None
    # The track then runs along the commanded direction from the anchor: no pull back across
    # the ground the U-turn covered (a line anchored at the reversal point lies ~13 m away).
    offsets = [signed_offset(p, anchor, reverse) for p in track]
    assert max(map(abs, offsets)) < 0.5
    assert abs(signed_offset(anchor, reversal_xy, reverse)) > 10.0


def test_a_line_without_a_start_holds_the_learnt_crab_angle_while_turning():
    g = LineOfSightGuidance()
    g.set_command(LineCommand(start_xy=(0.0, 0.0), direction_rad=0.0))
    _fly(g, (0.0, 0.0), 0.0, (0.0, 0.5), steps=3000)  # a 0.5 m/s current from the right: crab to the right
    crab = g._crab_rad()
    assert math.degrees(crab) == pytest.approx(math.degrees(math.asin(0.25)), abs=0.5)
    g.set_command(LineCommand(start_xy=None, direction_rad=math.pi))
    out = g.update((100.0, 0.0), 0.1, 0.0)  # still heading along +x: far off the new course
    assert g.line_start_xy is None
    # re-projected onto the reversed line the crab changes sign: the current now comes from its left
    assert out.heading_ref_rad == pytest.approx(wrap_angle(math.pi + crab), abs=1e-3)
    g.update((100.0, 0.0), 0.1, wrap_angle(math.pi + crab + math.radians(4.0)))  # within 5 deg: anchored
    assert g.line_start_xy == (100.0, 0.0)


def test_update_needs_a_finite_heading():
    g = LineOfSightGuidance()
    g.set_command(LineCommand(start_xy=None, direction_rad=0.0))
    with pytest.raises(ValueError, match="heading_rad = nan: must be finite"):
        g.update((0.0, 0.0), 0.1, math.nan)
