"""The estimators of the dual-sensor strategy, as pure functions (seed paper, sections III.B-E).

- the side-of-centreline test over the last s seconds (section III.B);
- the least-squares centreline through the most recent n points of L_T (eq. 3) and its
  direction CL_dir (eq. 4);
- the LCDP-S rule (section III.D) and the Declare-Source cluster and estimate (III.E, eq. 5-6);
- the baseline's rule: the most up-flow LCDPs clustered along the flow (Farrell, Pang and Li).

Every function accepts any finite input and answers with a finite result or a status that
says why there is none ("not_enough_points", "vertical", "not_clustered", "out_of_range");
none raises on geometry or returns NaN. Coordinates are first divided by a power of two that
brings them into [-2, 2] (exact), so that huge or tiny inputs neither overflow nor lose the
sign of a difference; every rule used here is invariant to that scaling.

Local frame (section III.D): x axis along CL_dir - 180 deg (down the plume), y axis its
left. "Most left" in the paper's figures is the smallest local x, the most up-flow point.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from plumesim.geometry import from_local, signed_offset, to_local, wrap_angle

__all__ = [
    "upflow_offset_posterior",
    "OK",
    "NOT_ENOUGH_POINTS",
    "VERTICAL",
    "NOT_CLUSTERED",
    "OUT_OF_RANGE",
    "CentrelineFit",
    "fit_centreline",
    "centreline_direction",
    "side_threshold",
    "SideWindow",
    "side_of_line",
    "local_frame_axis",
    "lcdp_s_rule",
    "Cluster",
    "upflow_cluster",
    "SourceEstimate",
    "source_estimate_eq56",
    "source_estimate_most_upflow",
    "SOURCE_ESTIMATORS",
    "SHORT",
    "fit_centreline_balanced",
    "source_estimate_robust",
]

OK = "ok"
NOT_ENOUGH_POINTS = "not_enough_points"
VERTICAL = "vertical"
NOT_CLUSTERED = "not_clustered"
OUT_OF_RANGE = "out_of_range"

# A fit is called vertical when the x spread is this small a fraction of the total spread:
# then |k| would exceed 1e6 and its sign is rounding noise.
_VERTICAL_RATIO = 1e-12


def _as_xy(points_xy) -> np.ndarray:
    arr = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"points_xy = {points_xy!r}: every coordinate must be finite")
    return arr


def _scaled(*arrays: np.ndarray) -> tuple[list[np.ndarray], float]:
    """The arrays divided by one power of two that maps their largest |coordinate| into [1, 2)."""
    peak = max((float(np.max(np.abs(a))) for a in arrays if a.size), default=0.0)
    if peak == 0.0:
        return list(arrays), 1.0
    # 2**(e - 1) rather than 2**e: the latter overflows for the largest floats.
    scale = math.ldexp(1.0, math.frexp(peak)[1] - 1)
    return [a / scale for a in arrays], scale


# ---------------------------------------------------------------------------------------
# Centreline: eq. 3 and eq. 4
# ---------------------------------------------------------------------------------------


def centreline_direction(slope: float) -> float:
    """Eq. 4: CL_dir = atan2(k, 1) + 180 deg (rad, wrapped to [-pi, pi)); it points up-flow (-x)."""
    return wrap_angle(math.atan2(slope, 1.0) + math.pi)


@dataclasses.dataclass(frozen=True)
class CentrelineFit:
    """A least-squares centreline y = y0 + k (x - x0), or why there is none."""

    status: str
    n_points: int
    slope: float | None = None
    """k of eq. 3."""
    through_xy: tuple[float, float] | None = None
    """The centroid (x0, y0) of the fitted points: the line passes through it."""
    direction_rad: float | None = None
    """The fitted direction when it is not eq. 4's (the frame-relative fit of dual_robust)."""

    @property
    def ok(self) -> bool:
        return self.status == OK

    @property
    def cl_dir_rad(self) -> float | None:
        """CL_dir by eq. 4 (or the fit's own direction), or None without a fit."""
        if not self.ok:
            return None
        return self.direction_rad if self.direction_rad is not None else centreline_direction(self.slope)

    @property
    def cl_angle_deg(self) -> float | None:
        """degrees(atan2(k, 1)): the small angle the paper's figures 6, 9, 11 report."""
        return math.degrees(math.atan2(self.slope, 1.0)) if self.ok else None


def fit_centreline(points_xy, n: int) -> CentrelineFit:
    """Eq. 3 on the most recent ``n`` points of ``points_xy`` (oldest first).

    Eq. 3 regresses y on x: ``k = (n Sxy - Sx Sy) / (n Sxx - Sx^2)``; it is computed in the
    equivalent centred form ``sum((x - x0)(y - y0)) / sum((x - x0)^2)``, which does not cancel
    catastrophically. Fewer than ``n`` points give "not_enough_points" (the paper fits exactly
    the most recent n); points with no spread in x give "vertical" (k is infinite and eq. 4's
    sign undefined): the caller keeps its previous CL_dir.
    """
    if n < 2:
        raise ValueError(f"n = {n!r}: must be >= 2")
    pts = _as_xy(points_xy)
    if len(pts) < n:
        return CentrelineFit(status=NOT_ENOUGH_POINTS, n_points=len(pts))
    recent = pts[-n:]
    (scaled,), scale = _scaled(recent)
    centre = scaled.mean(axis=0)
    d = scaled - centre
    sxx = float(np.dot(d[:, 0], d[:, 0]))
    syy = float(np.dot(d[:, 1], d[:, 1]))
    sxy = float(np.dot(d[:, 0], d[:, 1]))
    through = (float(centre[0]) * scale, float(centre[1]) * scale)
    if sxx == 0.0 or sxx <= _VERTICAL_RATIO * (sxx + syy):
        return CentrelineFit(status=VERTICAL, n_points=n, through_xy=through)
    return CentrelineFit(status=OK, n_points=n, slope=sxy / sxx, through_xy=through)


SHORT = "short"
_BALANCED_PASSES = 5


def fit_centreline_balanced(
    points_xy, n: int, reference_dir_rad: float, min_span_m: float, *, balanced: bool = True
) -> CentrelineFit:
    """dual_robust's centreline: a fit that the zigzag's own geometry does not tilt.

    Eq. 3 over the most recent n = 4 switch points tilts whenever those points alternate
    sides: with points at equal spacing along the plume and +-a across it, the slope is
    -0.04 a / m for 10 m spacing, 11 deg for a = 5 m, and its sign flips at every switch.
    Near the source, where the loops of Track-Out and Reacquire bunch the last points within
    a few metres along the plume, the same lateral scatter tilts the line by 20-30 deg. So:

    - the most recent n + 1 points are fitted with half weight on the oldest and the newest
      (the mean of the two n-point windows): an alternating zigzag then has no tilt;
    - the regression is of the lateral offset on the along-plume distance in the frame of the
      current CL_dir (``reference_dir_rad``), so that it works for any plume direction and its
      answer points up-flow like the estimate it refines;
    - the fit is refused ("short") unless the points span ``min_span_m`` along the plume:
      bunched points say where the plume is, not where it goes.

    With fewer than n + 1 points but at least n, or with ``balanced=False``, the most recent n
    points get equal weights (eq. 3 in the frame of the current CL_dir).
    """
    if n < 2:
        raise ValueError(f"n = {n!r}: must be >= 2")
    pts = _as_xy(points_xy)
    if len(pts) < n:
        return CentrelineFit(status=NOT_ENOUGH_POINTS, n_points=len(pts))
    recent = pts[-(n + 1) :] if balanced and len(pts) > n else pts[-n:]
    weights = np.ones(len(recent))
    if len(recent) > n:
        weights[0] = weights[-1] = 0.5
    w = weights / weights.sum()
    (scaled,), scale = _scaled(recent)
    origin = scaled.mean(axis=0)
    local = to_local(scaled, origin, reference_dir_rad)
    u, v = local[:, 0], local[:, 1]
    through = (float(origin[0]) * scale, float(origin[1]) * scale)
    if not float(u.max() - u.min()) >= min_span_m / scale:
        return CentrelineFit(status=SHORT, n_points=len(recent), through_xy=through)
    # Regress in the frame of the current estimate, then again in the frame of the answer: the
    # zigzag's offsets are across the plume only in a frame along it, where the half weights
    # cancel them exactly; each pass cuts the error about sixfold, five bring 25 deg to 0.01.
    direction = reference_dir_rad
    for _ in range(_BALANCED_PASSES):
        local = to_local(scaled, origin, direction)
        u, v = local[:, 0], local[:, 1]
        u0, v0 = float(np.dot(w, u)), float(np.dot(w, v))
        du, dv = u - u0, v - v0
        suu, svv = float(np.dot(w, du * du)), float(np.dot(w, dv * dv))
        if suu == 0.0 or suu <= _VERTICAL_RATIO * (suu + svv):
            return CentrelineFit(status=VERTICAL, n_points=len(recent), through_xy=through)
        frame = direction
        direction = wrap_angle(direction + math.atan(float(np.dot(w, du * dv)) / suu))
    centre = from_local(np.array([u0, v0]), origin, frame) * scale
    # k of the world line, for the log's small angle (eq. 4 read backwards).
    slope = math.tan(direction - math.pi) if abs(math.cos(direction)) > 1e-9 else None
    return CentrelineFit(
        status=OK if slope is not None else VERTICAL,
        n_points=len(recent),
        slope=slope,
        through_xy=(float(centre[0]), float(centre[1])),
        direction_rad=direction if slope is not None else None,
    )


# ---------------------------------------------------------------------------------------
# The side test (section III.B)
# ---------------------------------------------------------------------------------------


def side_threshold(window_samples: int, p_t: float) -> int:
    """[(s f) / p_T]: the count a side test must exceed (30 for 50 samples and p_T = 5/3).

    The brackets are the integer part; a relative tolerance keeps 50 / (50/30) from
    rounding down to 29.
    """
    if window_samples < 1 or not 1.0 < p_t < 2.0:
        raise ValueError(f"window_samples = {window_samples!r}, p_t = {p_t!r}: need >= 1 and 1 < p_T < 2")
    return int(math.floor(window_samples / p_t * (1.0 + 1e-12)))


class SideWindow:
    """The comparisons C(S_L) > C(S_R) and C(S_R) > C(S_L) over the most recent ``size`` samples.

    Cleared whenever Track-In-to-Right or -to-Left activates (section III.B: the vehicle
    "starts recording" on activation and keeps the most recent s seconds). Equal readings
    (both zero outside the plume) count for neither side.
    """

    def __init__(self, size: int):
        if size < 1:
            raise ValueError(f"size = {size!r}: must be >= 1")
        self.size = int(size)
        self._samples: collections.deque[int] = collections.deque()
        self.left_greater = 0
        self.right_greater = 0

    def clear(self) -> None:
        self._samples.clear()
        self.left_greater = 0
        self.right_greater = 0

    def __len__(self) -> int:
        return len(self._samples)

    @property
    def full(self) -> bool:
        """Whether the window holds its ``size`` (s f) readings."""
        return len(self._samples) == self.size

    def push(self, c_left: float, c_right: float) -> None:
        code = 1 if c_left > c_right else (-1 if c_right > c_left else 0)
        if len(self._samples) == self.size:
            old = self._samples.popleft()
            self.left_greater -= old == 1
            self.right_greater -= old == -1
        self._samples.append(code)
        self.left_greater += code == 1
        self.right_greater += code == -1


def side_of_line(point_xy, origin_xy, direction_rad: float) -> str:
    """'left' (port side of a vehicle moving along ``direction_rad``) or 'right'; on the line counts as right."""
    return "left" if signed_offset(point_xy, origin_xy, direction_rad) > 0.0 else "right"


# ---------------------------------------------------------------------------------------
# LCDP-S and Declare-Source (sections III.D-E, eq. 5-6)
# ---------------------------------------------------------------------------------------


def local_frame_axis(cl_dir_rad: float) -> float:
    """The local frame's x axis, CL_dir - 180 deg (section III.D): it points down the plume."""
    return wrap_angle(cl_dir_rad - math.pi)


def lcdp_s_rule(lcdp_xy, detections_xy, cl_dir_rad: float) -> bool:
    """Section III.D: the LCDP becomes an LCDP-S when the plume was detected on its down-flow
    side (local x > x_LCDP) and not on its up-flow side (local x < x_LCDP) during Reacquire.

    ``detections_xy`` are the detection points of one Reacquire-Plume; a detection exactly
    abreast of the LCDP (equal local x) is on neither side.
    """
    lcdp = _as_xy(lcdp_xy)
    det = _as_xy(detections_xy)
    if len(det) == 0:
        return False
    (lcdp_s, det_s), _ = _scaled(lcdp, det)
    x = to_local(det_s, lcdp_s[0], local_frame_axis(cl_dir_rad))[:, 0]
    return bool(np.any(x > 0.0) and not np.any(x < 0.0))


@dataclasses.dataclass(frozen=True)
class Cluster:
    """The most up-flow points of a set, if they cluster: indices into the input, most up-flow first."""

    status: str
    indices: tuple[int, ...] = ()
    span_m: float | None = None
    """Local-x distance from the most-left point to the last of the cluster (m)."""

    @property
    def ok(self) -> bool:
        return self.status == OK


def upflow_cluster(points_xy, cl_dir_rad: float, n: int, span_m: float) -> Cluster:
    """The most-left point and its right neighbours, ``n`` points in all, if within ``span_m`` along local x.

    Section III.E: "if the distance between the most left LCDP-S and its right N_D-th LCDP-S
    is small[er] than D_D, then the source is declared". N_D counts the most-left point itself,
    because eq. 5-6 take their extremes over "the four LCDP-S" with N_D = 4. The comparison is
    strict, as both sections III.E and IV word it. The same rule with n = 3, span 4 m along the
    flow is the Farrell/Pang/Li declaration of the baseline.
    """
    if n < 1:
        raise ValueError(f"n = {n!r}: must be >= 1")
    pts = _as_xy(points_xy)
    if len(pts) < n:
        return Cluster(status=NOT_ENOUGH_POINTS)
    (scaled,), scale = _scaled(pts)
    x = to_local(scaled, (0.0, 0.0), local_frame_axis(cl_dir_rad))[:, 0]
    order = np.argsort(x, kind="stable")[:n]
    span_scaled = float(x[order[-1]] - x[order[0]])
    if not span_scaled < span_m / scale:
        return Cluster(status=NOT_CLUSTERED)
    return Cluster(status=OK, indices=tuple(int(i) for i in order), span_m=span_scaled * scale)


@dataclasses.dataclass(frozen=True)
class SourceEstimate:
    """A declared source position (world m), or why there is none."""

    status: str
    xy: tuple[float, float] | None = None

    @property
    def ok(self) -> bool:
        return self.status == OK


def _world_estimate(local_xy_scaled, axis_rad: float, scale: float) -> SourceEstimate:
    world = from_local(np.asarray(local_xy_scaled, dtype=float), (0.0, 0.0), axis_rad)
    x, y = float(world[0]) * scale, float(world[1]) * scale
    if not (math.isfinite(x) and math.isfinite(y)):
        return SourceEstimate(status=OUT_OF_RANGE)
    return SourceEstimate(status=OK, xy=(x, y))


def source_estimate_eq56(points_xy, cl_dir_rad: float) -> SourceEstimate:
    """Eq. 5-6: x_s = x_min, y_s = (y_max + y_min) / 2 of the points in the local frame, back in the world."""
    pts = _as_xy(points_xy)
    if len(pts) == 0:
        return SourceEstimate(status=NOT_ENOUGH_POINTS)
    (scaled,), scale = _scaled(pts)
    axis = local_frame_axis(cl_dir_rad)
    local = to_local(scaled, (0.0, 0.0), axis)
    x_s = float(local[:, 0].min())
    y_s = 0.5 * float(local[:, 1].max()) + 0.5 * float(local[:, 1].min())
    return _world_estimate((x_s, y_s), axis, scale)


def source_estimate_most_upflow(points_xy, cl_dir_rad: float) -> SourceEstimate:
    """The baseline's estimate: the most up-flow point itself (Farrell, Pang and Li)."""
    pts = _as_xy(points_xy)
    if len(pts) == 0:
        return SourceEstimate(status=NOT_ENOUGH_POINTS)
    (scaled,), _ = _scaled(pts)
    x = to_local(scaled, (0.0, 0.0), local_frame_axis(cl_dir_rad))[:, 0]
    best = pts[int(np.argmin(x))]
    return SourceEstimate(status=OK, xy=(float(best[0]), float(best[1])))


SOURCE_ESTIMATORS = {"eq56": source_estimate_eq56, "most_left": source_estimate_most_upflow}
"""Section III.E's two estimates from the declaring cluster: 'eq56', x_min and the mid-range of
y in the local frame (eq. 5-6); 'most_left', "the most left of the LCDP-S in the local
coordinate system"."""


def upflow_offset_posterior(
    track_xy, detected, tip_xy, cl_dir_rad: float, *, reach_m: float, half_width_m: float, limit_m: float, band_m: float,
    step_m: float = 0.05,
) -> float:  # fmt: skip
    """dual_robust's along-plume correction to the tip of the detections (m, + up-flow): the
    posterior mean of where the plume starts, from the samples that did *not* detect.

    The plume starts at the source and reaches ``reach_m`` up-flow of it at most (the source's
    own puffs), so the tip of the detections lies at most ``reach_m`` up-flow of the source: the
    source is at ``s >= -reach_m`` from the tip. It is at most ``limit_m`` up-flow of the tip (the
    verification leg, or a sweep, found no plume there). In between, every sample of the sensors
    (``track_xy``, ``detected``) within ``half_width_m`` of the plume's axis through ``tip_xy`` and
    up-flow of the tip, that did not detect, lies inside the plume if the source is at s (up-flow
    of the sample less ``reach_m``), and there a sample detects with probability p: the share of
    the samples detecting within ``band_m`` down-flow of the tip, the same width across. So the
    likelihood of s is (1 - p) ** n(s), n(s) the non-detecting samples up-flow of the tip and
    short of s + reach_m; with a flat prior on [-reach_m, limit_m) the posterior mean follows.
    A tip that many clean samples lie just up-flow of moves down-flow toward -reach_m; one with
    none stays up-flow. 0 when no sample lies in the band down-flow of the tip.
    """
    pts = _as_xy(track_xy)
    det = np.asarray(detected, dtype=bool).reshape(-1)
    if len(pts) == 0:
        return 0.0
    local = to_local(pts, tip_xy, local_frame_axis(cl_dir_rad))
    upflow, inside = -local[:, 0], np.abs(local[:, 1]) <= half_width_m
    below = inside & (upflow <= 0.0) & (upflow >= -band_m)
    if not below.any():
        return 0.0
    p = min(max(float(det[below].mean()), 0.02), 0.98)
    clean = np.sort(upflow[inside & ~det & (upflow > 0.0)])
    s = np.arange(-reach_m, limit_m, step_m)
    n = np.searchsorted(clean, s + reach_m, side="right")
    weight = np.exp(n * math.log1p(-p))
    return float((s * weight).sum() / weight.sum())


def source_estimate_robust(
    cluster_xy,
    detections_xy,
    cl_dir_rad: float,
    *,
    near_m: float,
    band_m: float,
    plume_width_m: float,
    radius_base_m: float,
    radius_per_m: float,
    track=None,
    track_kwargs=None,
):
    """dual_robust's estimate from all the evidence near a declaring cluster, with the radius it states.

    The LCDP-S are where the plume was *left*, mostly through its edges, 2-4 m off its axis
    near the source (the detectable plume there is about 5 m wide: the 1.5 m reach of the 0.5 m
    puffs on each side of a 1-2 m core); eq. 6's mid-range of four such points is 2-3 m off.
    The detections themselves say more: the source is at the up-flow tip of the cloud of
    detections around the cluster. So, in the local frame of CL_dir:

    - the detections within ``near_m`` of the most up-flow point of the cluster (the cluster
      itself if there are none);
    - along the plume, the most up-flow of them (the tip);
    - across it, the mid-range of those within ``band_m`` down-flow of the tip: both edges of
      the narrow plume near the source, whose midpoint is its axis.

    - along it again, when the sensors' track ``(track_xy, detected)`` is given: the tip moved by
      :func:`upflow_offset_posterior` (``track_kwargs``: its reach_m, half_width_m, limit_m;
      band_m is this function's).

    The radius is ``radius_base_m`` plus ``radius_per_m`` times half of what the band misses of
    ``plume_width_m`` (a band that saw one edge only is unsure across the plume).
    Returns ``(SourceEstimate, radius_m)``.
    """
    pts = _as_xy(cluster_xy)
    if len(pts) == 0:
        return SourceEstimate(status=NOT_ENOUGH_POINTS), None
    det = _as_xy(detections_xy)
    (pts_s, det_s), scale = _scaled(pts, det)
    axis = local_frame_axis(cl_dir_rad)
    cluster = to_local(pts_s, (0.0, 0.0), axis)
    anchor = cluster[int(np.argmin(cluster[:, 0]))]
    local = to_local(det_s, (0.0, 0.0), axis)
    near = local[np.hypot(local[:, 0] - anchor[0], local[:, 1] - anchor[1]) <= near_m / scale] if len(local) else local
    if len(near) == 0:
        near = cluster
    tip = float(near[:, 0].min())
    band = near[near[:, 0] <= tip + band_m / scale]
    y_lo, y_hi = float(band[:, 1].min()), float(band[:, 1].max())
    missing = max(0.0, plume_width_m - (y_hi - y_lo) * scale)
    radius = radius_base_m + radius_per_m * 0.5 * missing
    y_axis = 0.5 * y_lo + 0.5 * y_hi
    if track is not None:
        tip_world = _world_estimate((tip, y_axis), axis, scale)
        if tip_world.ok:
            shift = upflow_offset_posterior(*track, tip_world.xy, cl_dir_rad, band_m=band_m, **(track_kwargs or {}))
            tip -= shift / scale  # local x runs down the plume
    estimate = _world_estimate((tip, y_axis), axis, scale)
    if not (estimate.ok and math.isfinite(radius)):
        return SourceEstimate(status=OUT_OF_RANGE), None
    return estimate, radius
