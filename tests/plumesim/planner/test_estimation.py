"""The estimators against hand-computed cases (eq. 3-6, the side test, LCDP-S) and property tests."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plumesim.planner.estimation import (
    NOT_CLUSTERED,
    NOT_ENOUGH_POINTS,
    OK,
    OUT_OF_RANGE,
    VERTICAL,
    SideWindow,
    centreline_direction,
    fit_centreline,
    lcdp_s_rule,
    local_frame_axis,
    side_of_line,
    side_threshold,
    source_estimate_eq56,
    source_estimate_most_upflow,
    upflow_cluster,
    upflow_offset_posterior,
)

# --- eq. 3 and eq. 4 ----------------------------------------------------------------------


def test_eq3_hand_computed_slope():
    # Sx = 6, Sy = 10, Sxy = 19, Sxx = 14: k = (4*19 - 6*10) / (4*14 - 6^2) = 16 / 20.
    fit = fit_centreline([(0, 1), (1, 3), (2, 2), (3, 4)], n=4)
    assert fit.status == OK
    assert fit.slope == pytest.approx(0.8, abs=1e-12)
    assert fit.through_xy == pytest.approx((1.5, 2.5))


def test_eq3_uses_only_the_most_recent_n_points():
    old = [(100.0, -50.0), (-30.0, 70.0)]
    fit = fit_centreline(old + [(0, 1), (1, 3), (2, 2), (3, 4)], n=4)
    assert fit.slope == pytest.approx(0.8, abs=1e-12)


def test_eq4_points_up_flow_and_reports_the_small_angle():
    fit = fit_centreline([(0, 0), (1, 1), (2, 2), (3, 3)], n=4)
    # atan2(1, 1) + 180 deg = 225 deg, wrapped to -135 deg; the figures' small angle is 45 deg.
    assert math.degrees(fit.cl_dir_rad) == pytest.approx(-135.0)
    assert fit.cl_angle_deg == pytest.approx(45.0)
    # A horizontal centreline points exactly up-flow (-x).
    assert math.degrees(centreline_direction(0.0)) == pytest.approx(-180.0)
    assert math.cos(centreline_direction(0.1)) < 0


def test_paper_like_mapping_points_give_a_small_angle():
    # Four boundary points of two tracklines across a plume along x (figure 2 pattern).
    fit = fit_centreline([(452.6, -21.3), (447.0, 18.0), (439.0, 19.0), (434.0, -20.0)], n=4)
    assert fit.ok and abs(fit.cl_angle_deg) < 10.0


def test_vertical_fit_has_no_direction():
    fit = fit_centreline([(5, 0), (5, 1), (5, 2), (5, 3)], n=4)
    assert fit.status == VERTICAL and fit.slope is None and fit.cl_dir_rad is None
    coincident = fit_centreline([(2, 2)] * 4, n=4)
    assert coincident.status == VERTICAL


def test_fewer_than_n_points():
    fit = fit_centreline([(0, 0), (1, 1), (2, 2)], n=4)
    assert fit.status == NOT_ENOUGH_POINTS and fit.n_points == 3 and fit.cl_dir_rad is None
    assert fit_centreline([], n=4).status == NOT_ENOUGH_POINTS


def test_fit_rejects_nan():
    with pytest.raises(ValueError, match="finite"):
        fit_centreline([(0, 0), (1, math.nan), (2, 2), (3, 3)], n=4)


# --- the side test -----------------------------------------------------------------------


def test_side_threshold_is_thirty_of_fifty():
    assert side_threshold(50, 50.0 / 30.0) == 30
    assert side_threshold(50, 5.0 / 3.0) == 30  # 50 / 1.6666666666666667 is 29.999999999999996
    assert side_threshold(50, 1.5) == 33
    assert side_threshold(10, 1.9) == 5
    with pytest.raises(ValueError):
        side_threshold(50, 2.0)


def test_side_window_counts_and_forgets():
    w = SideWindow(50)
    for _ in range(31):
        w.push(0.5, 0.1)
    for _ in range(5):
        w.push(0.0, 0.0)  # equal readings count for neither side
    assert (w.left_greater, w.right_greater, len(w)) == (31, 0, 36)
    for _ in range(50):
        w.push(0.1, 0.2)
    assert (w.left_greater, w.right_greater, len(w)) == (0, 50, 50)
    w.clear()
    assert (w.left_greater, w.right_greater, len(w)) == (0, 0, 0)


def test_side_of_line_port_is_left():
    # Facing -x (up-flow), port is -y.
    assert side_of_line((0.0, -1.0), (0.0, 0.0), math.pi) == "left"
    assert side_of_line((0.0, 1.0), (0.0, 0.0), math.pi) == "right"


# --- LCDP-S (section III.D) ------------------------------------------------------------------


def test_local_frame_axis_points_down_the_plume():
    assert math.degrees(local_frame_axis(math.pi)) == pytest.approx(0.0)
    assert math.degrees(local_frame_axis(math.radians(90))) == pytest.approx(-90.0)


@pytest.mark.parametrize(
    "detections, expected",
    [
        ([(110.0, 3.0)], True),  # down-flow only
        ([(95.0, 0.0)], False),  # up-flow only
        ([(95.0, 0.0), (110.0, 3.0)], False),  # both sides
        ([(100.0, 5.0)], False),  # abreast: neither side
        ([], False),
    ],
)
def test_lcdp_s_rule_plume_along_x(detections, expected):
    assert lcdp_s_rule((100.0, 0.0), detections, math.pi) is expected


def test_lcdp_s_rule_in_a_rotated_frame():
    # CL_dir = 90 deg: up-flow is +y, down-flow is -y.
    cl = math.radians(90)
    assert lcdp_s_rule((0.0, 0.0), [(0.0, -10.0)], cl) is True
    assert lcdp_s_rule((0.0, 0.0), [(0.0, 10.0)], cl) is False


# --- Declare-Source (section III.E, eq. 5-6) ------------------------------------------------


def test_cluster_takes_the_most_left_and_its_right_neighbours():
    points = [(60.0, 0.0), (52.0, 1.0), (51.0, -1.0), (70.0, 0.0), (55.0, 2.0)]
    cluster = upflow_cluster(points, math.pi, n=4, span_m=20.0)
    assert cluster.status == OK
    assert cluster.indices == (2, 1, 4, 0)
    assert cluster.span_m == pytest.approx(9.0)


def test_cluster_comparison_is_strict_and_counts_the_most_left_point():
    points = [(60.0, 0.0), (52.0, 1.0), (51.0, -1.0), (70.0, 0.0), (55.0, 2.0)]
    assert upflow_cluster(points, math.pi, n=4, span_m=9.0).status == NOT_CLUSTERED
    assert upflow_cluster(points, math.pi, n=4, span_m=9.0 + 1e-9).status == OK
    assert upflow_cluster(points[:3], math.pi, n=4, span_m=20.0).status == NOT_ENOUGH_POINTS


def test_cluster_is_measured_along_the_local_x_axis_only():
    # Spread 40 m across the plume but 1 m along it: clustered.
    points = [(50.0, -20.0), (50.5, 20.0), (51.0, 0.0), (50.2, 5.0)]
    assert upflow_cluster(points, math.pi, n=4, span_m=2.0).ok


def test_eq56_plume_along_x():
    points = [(51.0, -1.0), (52.0, 2.0), (55.0, 0.5), (60.0, -3.0)]
    est = source_estimate_eq56(points, math.pi)
    assert est.status == OK
    assert est.xy == pytest.approx((51.0, -0.5))


def test_eq56_in_a_rotated_local_frame():
    # CL_dir = 90 deg: local x = -y_world, local y = x_world. Local points (1, 0), (2, 2), (5, -1):
    # x_s = 1, y_s = (2 - 1) / 2 = 0.5, i.e. world (0.5, -1).
    est = source_estimate_eq56([(0.0, -1.0), (2.0, -2.0), (-1.0, -5.0)], math.radians(90))
    assert est.xy == pytest.approx((0.5, -1.0))


def test_most_upflow_estimate():
    est = source_estimate_most_upflow([(0.0, -1.0), (2.0, -2.0), (-1.0, -5.0)], math.radians(90))
    assert est.xy == pytest.approx((0.0, -1.0))
    assert source_estimate_most_upflow([], 0.0).status == NOT_ENOUGH_POINTS
    assert source_estimate_eq56([], 0.0).status == NOT_ENOUGH_POINTS


# --- properties: any finite input gives a finite answer or a clear status -------------------

finite = st.floats(allow_nan=False, allow_infinity=False)
points_lists = st.lists(st.tuples(finite, finite), min_size=0, max_size=8)


@settings(max_examples=300, deadline=None)
@given(points=points_lists, n=st.integers(min_value=2, max_value=6))
def test_property_fit_is_finite_or_says_why(points, n):
    fit = fit_centreline(points, n)
    assert fit.status in (OK, VERTICAL, NOT_ENOUGH_POINTS)
    if fit.ok:
        assert math.isfinite(fit.slope)
        assert -math.pi <= fit.cl_dir_rad < math.pi
        assert math.isfinite(fit.cl_angle_deg)
    if fit.through_xy is not None:
        assert all(map(math.isfinite, fit.through_xy))


@settings(max_examples=300, deadline=None)
@given(points=points_lists, cl=finite, n=st.integers(min_value=1, max_value=5), span=st.floats(1e-3, 1e3))
def test_property_cluster_and_estimates(points, cl, n, span):
    cluster = upflow_cluster(points, cl, n, span)
    assert cluster.status in (OK, NOT_CLUSTERED, NOT_ENOUGH_POINTS)
    if cluster.ok:
        assert len(cluster.indices) == n and 0.0 <= cluster.span_m < span
    for estimate in (source_estimate_eq56(points, cl), source_estimate_most_upflow(points, cl)):
        assert estimate.status in (OK, NOT_ENOUGH_POINTS, OUT_OF_RANGE)
        if estimate.ok:
            assert all(map(math.isfinite, estimate.xy))
        else:
            assert estimate.xy is None


@settings(max_examples=300, deadline=None)
@given(lcdp=st.tuples(finite, finite), detections=points_lists, cl=finite)
def test_property_lcdp_s_rule_is_a_plain_bool(lcdp, detections, cl):
    assert lcdp_s_rule(lcdp, detections, cl) in (True, False)


@settings(max_examples=200, deadline=None)
@given(points=st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6)), min_size=1, max_size=8), cl=st.floats(-4, 4))
def test_property_eq56_estimate_lies_in_the_local_bounding_box(points, cl):
    est = source_estimate_eq56(points, cl)
    assert est.ok
    axis = local_frame_axis(cl)
    c, s = math.cos(axis), math.sin(axis)
    local = np.array([(x * c + y * s, -x * s + y * c) for x, y in points])
    ex, ey = est.xy
    lx, ly = ex * c + ey * s, -ex * s + ey * c
    tol = 1e-9 * (1.0 + np.max(np.abs(local)))
    assert lx == pytest.approx(local[:, 0].min(), abs=tol)
    assert local[:, 1].min() - tol <= ly <= local[:, 1].max() + tol


# --- dual_robust's estimators (plumesim.planner.robust, rules 1 and 4) ----------------------

from plumesim.geometry import wrap_angle  # noqa: E402
from plumesim.planner.estimation import SHORT, SourceEstimate, fit_centreline_balanced, source_estimate_robust  # noqa: E402


def zigzag(n, spacing_m=10.0, amplitude_m=5.0, direction_rad=math.pi, origin=(100.0, 0.0)):
    """Switch points alternating +-amplitude across a line, equally spaced along it (up-flow first)."""
    c, s = math.cos(direction_rad), math.sin(direction_rad)
    return [
        (origin[0] + i * spacing_m * c - (-1) ** i * amplitude_m * s, origin[1] + i * spacing_m * s + (-1) ** i * amplitude_m * c)
        for i in range(n)
    ]


def test_eq3_tilts_on_a_zigzag_and_the_balanced_fit_does_not():
    points = zigzag(5)
    # Eq. 3 on the last four: slope -0.04 a per metre of spacing = -0.2, an 11 deg tilt.
    assert fit_centreline(points, 4).cl_angle_deg == pytest.approx(math.degrees(math.atan(0.2)), abs=1e-9)
    fit = fit_centreline_balanced(points, 4, math.radians(170.0), 20.0)
    assert fit.ok and math.degrees(fit.cl_dir_rad) == pytest.approx(180.0, abs=0.01)
    assert fit.through_xy[1] == pytest.approx(0.0, abs=0.01)


@pytest.mark.parametrize("direction_deg", [120.0, 180.0, -140.0])
def test_balanced_fit_finds_the_direction_of_a_zigzag_in_any_frame(direction_deg):
    direction = math.radians(direction_deg)
    fit = fit_centreline_balanced(zigzag(7, direction_rad=direction), 4, direction + math.radians(25.0), 20.0)
    assert fit.ok and math.degrees(wrap_angle(fit.cl_dir_rad - direction)) == pytest.approx(0.0, abs=0.01)


def test_balanced_fit_refuses_points_bunched_along_the_plume():
    points = [(58.0, 2.0), (52.0, -3.0), (55.0, 2.5), (51.0, -1.0), (56.0, 3.0)]  # loops near a source
    assert fit_centreline(points, 4).ok  # eq. 3 fits them, tilted by 25 deg
    fit = fit_centreline_balanced(points, 4, math.pi, 20.0)
    assert fit.status == SHORT and not fit.ok and fit.cl_dir_rad is None
    assert fit_centreline_balanced(points, 4, math.pi, 0.0).ok  # the guard off


def test_without_the_half_weights_the_zigzag_tilts_the_fit_again():
    fit = fit_centreline_balanced(zigzag(5), 4, math.pi, 20.0, balanced=False)
    assert fit.n_points == 4 and abs(math.degrees(wrap_angle(fit.cl_dir_rad - math.pi))) > 8.0


ROBUST = dict(near_m=15.0, band_m=5.0, plume_width_m=5.0, radius_base_m=2.0, radius_per_m=1.0)


def test_robust_estimate_is_the_tip_of_the_detections_and_the_mid_range_across_it():
    # LCDP-S left through the edges of a plume along -x from (50, 0); detections across it.
    lcdp_s = [(51.0, 2.5), (50.5, -2.4), (53.0, 3.0), (58.0, 2.8)]
    detections = [(49.6, 0.3), (50.5, -2.5), (51.0, 2.5), (53.0, -1.0), (54.4, 0.2), (60.0, 4.0), (120.0, 9.0)]
    est, radius = source_estimate_robust(lcdp_s, detections, math.pi, **ROBUST)
    assert est.xy == pytest.approx((49.6, 0.0))  # the tip; across: (2.5 - 2.5) / 2 from x <= 54.6
    assert radius == pytest.approx(2.0)  # the band spans the 5 m plume: nothing missing
    assert source_estimate_eq56(lcdp_s, math.pi).xy == pytest.approx((50.5, 0.3))
    one_edge = [(49.8, 2.0), (51.0, 2.6), (52.0, 3.0)]
    est, radius = source_estimate_robust(lcdp_s, one_edge, math.pi, **ROBUST)
    assert est.xy == pytest.approx((49.8, 2.5)) and radius == pytest.approx(2.0 + 0.5 * (5.0 - 1.0))
    # no detections near the cluster: its own points stand in
    est, _ = source_estimate_robust(lcdp_s, [(300.0, 0.0)], math.pi, **ROBUST)
    assert est.xy == pytest.approx((50.5, 0.3))
    assert source_estimate_robust([], detections, math.pi, **ROBUST) == (SourceEstimate(status=NOT_ENOUGH_POINTS), None)


@settings(max_examples=300, deadline=None)
@given(points=points_lists, n=st.integers(min_value=2, max_value=6), ref=st.floats(-10, 10), span=st.floats(0, 1e3))
def test_property_balanced_fit_is_finite_or_says_why(points, n, ref, span):
    fit = fit_centreline_balanced(points, n, ref, span)
    assert fit.status in (OK, VERTICAL, NOT_ENOUGH_POINTS, SHORT)
    if fit.ok:
        assert math.isfinite(fit.slope) and -math.pi <= fit.cl_dir_rad < math.pi
        assert math.cos(fit.cl_dir_rad - ref) >= -1e-12  # it refines the reference, never reverses it
    if fit.through_xy is not None:
        assert all(map(math.isfinite, fit.through_xy))


@settings(max_examples=300, deadline=None)
@given(
    points=st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6)), min_size=1, max_size=8),
    detections=st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6)), min_size=0, max_size=12),
    cl=st.floats(-4, 4),
)
def test_property_robust_estimate_lies_among_the_evidence(points, detections, cl):
    est, radius = source_estimate_robust(points, detections, cl, **ROBUST)
    assert est.ok and math.isfinite(radius) and 2.0 <= radius <= 2.0 + 2.5 + 1e-9
    axis = local_frame_axis(cl)
    c, s = math.cos(axis), math.sin(axis)
    evidence = np.array([(x * c + y * s, -x * s + y * c) for x, y in points + detections])
    ex, ey = est.xy
    lx, ly = ex * c + ey * s, -ex * s + ey * c
    tol = 1e-9 * (1.0 + np.max(np.abs(evidence)))
    assert evidence[:, 0].min() - tol <= lx <= evidence[:, 0].max() + tol
    assert evidence[:, 1].min() - tol <= ly <= evidence[:, 1].max() + tol


@settings(max_examples=200, deadline=None)
@given(points=points_lists, detections=points_lists, cl=finite)
def test_property_robust_estimate_is_finite_or_says_why(points, detections, cl):
    est, radius = source_estimate_robust(points, detections, cl, **ROBUST)
    assert est.status in (OK, NOT_ENOUGH_POINTS, OUT_OF_RANGE)
    assert (est.xy is not None and all(map(math.isfinite, est.xy)) and math.isfinite(radius)) if est.ok else radius is None


POSTERIOR = dict(reach_m=1.0, half_width_m=2.0, limit_m=4.0, band_m=5.0)


def _samples(along_up, across=0.0, detected=False, tip=(50.0, 0.0)):
    """Samples on a plume along -x from ``tip`` (CL_dir 180 deg): ``along_up`` m up-flow of the tip."""
    xy = [(tip[0] - u, tip[1] + across) for u in along_up]
    return xy, [detected] * len(xy)


def test_the_up_flow_offset_is_the_posterior_mean_of_where_the_plume_starts():
    # Half the samples down-flow of the tip detect: p = 0.5.
    below_xy, below_det = _samples(np.linspace(-4.0, 0.0, 20))
    below_det = [k % 2 == 0 for k in range(20)]
    # No clean sample up-flow of the tip: the flat prior's mean over [-1, 4) m.
    s = upflow_offset_posterior(below_xy, below_det, (50.0, 0.0), math.pi, **POSTERIOR)
    assert s == pytest.approx(np.arange(-1.0, 4.0, 0.05).mean())
    # Clean samples every 0.1 m from 0.12 m up-flow of the tip to 4 m (off the grid: no ties): the plume cannot start much past the
    # tip less the 1 m reach; n(s) samples make s (1 - p)^n(s) less likely.
    up_xy, up_det = _samples(np.arange(0.12, 4.0, 0.1))
    s = upflow_offset_posterior(below_xy + up_xy, below_det + up_det, (50.0, 0.0), math.pi, **POSTERIOR)
    grid = np.arange(-1.0, 4.0, 0.05)
    n = np.array([np.sum(np.arange(0.12, 4.0, 0.1) <= g + 1.0) for g in grid])
    assert s == pytest.approx((grid * 0.5**n).sum() / (0.5**n).sum(), abs=1e-9)
    assert -1.0 < s < -0.85
    # The same clean samples 3 m off the axis (outside its 2 m) say nothing.
    off_xy, off_det = _samples(np.arange(0.12, 4.0, 0.1), across=3.0)
    assert upflow_offset_posterior(below_xy + off_xy, below_det + off_det, (50.0, 0.0), math.pi, **POSTERIOR) == pytest.approx(
        np.arange(-1.0, 4.0, 0.05).mean()
    )
    # Clean samples down-flow of the tip are no evidence on where the plume starts.
    more_xy, more_det = _samples(np.arange(-4.0, 0.0, 0.1))
    assert upflow_offset_posterior(below_xy + more_xy, below_det + more_det, (50.0, 0.0), math.pi, **POSTERIOR) > 1.0
    # Nothing down-flow of the tip to measure p from: the tip stays.
    assert upflow_offset_posterior(up_xy, up_det, (50.0, 0.0), math.pi, **POSTERIOR) == 0.0
    assert upflow_offset_posterior([], [], (50.0, 0.0), math.pi, **POSTERIOR) == 0.0


@settings(max_examples=200, deadline=None)
@given(
    # 0.013 m off every boundary the function draws (the tip, the band's ends, the half-width, its
    # 0.05 m grid), where rounding in the rotation could tip a sample either way
    along=st.lists(st.integers(-60, 60).map(lambda k: k / 10 + 0.013), min_size=1, max_size=30),
    across=st.lists(st.integers(-30, 30).map(lambda k: k / 10 + 0.013), min_size=30, max_size=30),
    detected=st.lists(st.booleans(), min_size=30, max_size=30),
    angle=st.floats(-math.pi, math.pi),
)
def test_property_up_flow_offset_is_bounded_and_turns_with_the_plume(along, across, detected, angle):
    tip = np.array([50.0, -20.0])
    up = np.array([math.cos(angle), math.sin(angle)])
    left = np.array([-up[1], up[0]])
    xy = [tuple(tip + a * up + c * left) for a, c in zip(along, across)]
    det = detected[: len(xy)]
    s = upflow_offset_posterior(xy, det, tuple(tip), angle, **POSTERIOR)
    assert -1.0 - 1e-12 <= s < 4.0
    # the same samples about a plume along -x through the origin: the same offset
    xy0 = [(-a, c) for a, c in zip(along, across)]
    assert upflow_offset_posterior(xy0, det, (0.0, 0.0), math.pi, **POSTERIOR) == pytest.approx(s, abs=1e-9)
    # with the track, the robust estimate moves by that offset along the plume
    est0, _ = source_estimate_robust([tuple(tip)], [tuple(tip)], angle, **ROBUST)
    est1, _ = source_estimate_robust(
        [tuple(tip)],
        [tuple(tip)],
        angle,
        **ROBUST,
        track=(xy, det),
        track_kwargs=dict(reach_m=1.0, half_width_m=2.0, limit_m=4.0),
    )
    assert np.array(est1.xy) == pytest.approx(np.array(est0.xy) + s * up, abs=1e-6)
