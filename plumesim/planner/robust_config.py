"""``dual_robust``'s parameters: the paper's (:class:`~plumesim.planner.config.PlannerConfig`) and
those of its ten rules (each rule is described in :mod:`plumesim.planner.robust`)."""

from __future__ import annotations

from plumesim.planner.config import PlannerConfig
from plumesim.validation import ConfigError, check_bool, check_int, check_nonnegative, check_positive, check_range, config

__all__ = ["RobustPlannerConfig"]


@config
class RobustPlannerConfig(PlannerConfig):
    """The paper's parameters (PlannerConfig) and those of the ten rules of ``dual_robust``."""

    d_t_m: float = 8.0
    """Rule 8, D_T of section III.B (m): Track-In's distance without a detection before the plume
    is lost, 8 m where the paper flies 5 (``PlannerConfig.d_t_m``). III.B asks D_T to bridge the
    gaps of an intermittent plume; in the strongly moving plume those gaps are longer, and each
    false loss costs a Track-Out and a Reacquire that re-detects down-flow. On dynamic_strong
    seeds 200-299 (rules 1-7): 91 -> 99 of 100 within 5 m, the successes' mean time 1288 ->
    1213 s (README, "How dual_robust was chosen")."""
    source_estimator: str = "robust"
    """Rule 4's estimate ('robust'), or one of the paper's two (III.E) with rule 4's radius."""
    fit_balanced: bool = True
    """Rule 1: fit n + 1 points with half-weighted ends (False: the n points of eq. 3, equally weighted)."""
    fit_min_span_m: float = 20.0
    """Rule 1: the fitted points must span this far along the plume (m), two zigzag legs' advance; 0 turns the guard off."""
    max_track_offset_deg: float = 30.0
    """Rule 5: CL_dir is held within this angle of the assumed up-flow direction f_dir + 180 deg
    (deg); a fit farther off is clamped to the bound; 90 or more leaves it free. On seeds 100-109
    of dynamic_strong: 5 of 10 within 5 m free, 8 at 45 deg, 10 at 30 deg; 20 deg cost meander
    3 of 10 (2 far off), 30 deg none (README, "How dual_robust was chosen")."""
    remap_after_losses: int = 4
    """Rule 2: Track-In losses in a row, each without a side switch and all on one side, that prove CL_dir wrong."""
    remap_side_margin_m: float = 3.0
    """Rule 2: an LCDP counts as on one side when it is this far from the estimated centreline (m):
    twice the detectable plume's half-width near the source, where losses past the source are
    on the centreline."""
    remap_ignore_near_lcdp_s_m: float = 10.0
    """Rule 2: losses within this distance of an LCDP-S do not count (m): near the source the plume
    is left past its end, not through a side, and the centreline fitted tens of metres down-flow
    may pass a few metres off; a wrong CL_dir at a plume edge is the verification leg's to catch."""
    remap_search_half_width_m: float = 60.0
    """Rule 2: after forgetting, Find-Plume's legs reverse this far to either side of the last LCDP
    (m), not at the area's edges 250 m away: the plume was just there."""
    max_cl_offset_deg: float = 60.0
    """Rule 3: a candidate is refused, and the plume re-mapped, when CL_dir is more than this far
    from the assumed up-flow direction f_dir + 180 deg (deg): the paper's runs declared at small
    angles of 0.8, -24.4 and -33.5 deg, and near a source "the plume centerline will be parallel
    with the flow direction" (III.E). A candidate outside the operational area is refused too."""
    max_cluster_lateral_m: float = 10.0
    """Rule 3: the N_D LCDP-S may spread this much across the plume (m): the plume near the
    source is a few metres wide, its far edges tens of metres apart."""
    verify_upflow_m: float = 4.0
    """Rule 3: how far up-flow of the candidate the verification leg crosses the plume (m): past
    the 1.5 m that the source's own puffs reach up-flow of it, short of the 4-8 m down-flow at
    which LCDP-S gathered in a pass that never reached the source lie."""
    verify_half_width_m: float = 10.0
    """Rule 3: the leg's half-length across the plume (m): it also crosses a plume whose true
    axis is 60 deg off CL_dir (4 m tan 60 deg = 6.9 m) with the 2.5 m half-width of the plume
    near the source (15 m, measured first, was sized for a leg 8 m up-flow)."""
    verify_reuse_sweeps: bool = True
    """Rule 3: the leg flies only what the sensors have not just swept. Within the last
    ``verify_memory_s``, samples from ``verify_margin_m`` to ``verify_upflow_m + verify_band_m``
    up-flow of the candidate, none of them (nor any other up-flow) detecting, cover the leg's
    width from either end with no gap over ``verify_gap_m``; the leg is cut to the rest, and
    left out when nothing is left. Reacquire's up-flow edge (III.D) is such a sweep."""
    verify_memory_s: float = 120.0
    """Rule 3: how old a sweep may be (s): about two rectangles' time; older ground may have seen the plume move."""
    verify_band_m: float = 4.0
    """Rule 3: the swept band reaches this far up-flow past the leg's own line (m)."""
    verify_gap_m: float = 3.0
    """Rule 3: the largest gap across the plume a sweep may leave (m): a detectable plume near the
    source is at least a core plus the puffs' 1.5 m reach wide."""
    verify_margin_m: float = 2.0
    """Rule 3: a detection refutes the candidate only this far up-flow of it (m): the leg itself
    is ``verify_upflow_m`` up-flow, the approach to it passes over the candidate."""
    drift_points: int = 3
    """Rule 6: this many LCDP-S in a row, each ``drift_step_m`` down-flow of the one before, mark a
    drifting plume end (0 turns the rule off). Three: two steps; a source's LCDP-S scatter within
    D_D = 20 m (III.E), and two 8 m steps down the flow in a row is rare there."""
    drift_step_m: float = 8.0
    """Rule 6: the least step down-flow between LCDP-S gathered one after the other (m): a
    Reacquire cycle of 25-35 s at the mean current's 0.5 m/s carries a torn-off end 12-18 m
    down (dynamic_strong seed 8: seven LCDP-S 12-16 m and 30-47 s apart)."""
    source_gain: float = 3.0
    """Rule 7: a candidate is refused, and the plume mapped again, unless the highest reading within
    ``estimate_near_m`` of its LCDP-S in the last ``estimate_memory_s`` is this many times the
    highest of the first ``reference_window_s`` after the first detection (0 turns the rule off).
    Near a source the plume is strongest. On the tuning seeds (100-139 of the paper's tasks,
    140-299 of dynamic_strong) the 266 declarations read 5.1-396 times their far plume (median
    28; 8.1 and more but one), the five candidates refused at plume ends 180-280 m down-flow
    0.7-2.0 times:
    3 lies between the two (their geometric mean, 3.2, rounded). It assumes, as the paper's runs
    do, that the plume is first met far down-flow of the source (there 215-334 m)."""
    reference_window_s: float = 60.0
    """Rule 7: how long after the first detection the far plume's reference peak is gathered (s)."""
    reference_min_distance_m: float = 50.0
    """Rule 7: only the reference readings taken at least this far down-flow (along f_dir) of a candidate's
    LCDP-S are its far plume (m); with none the rule does not apply. The paper's runs first meet the
    plume 215-334 m down-flow; a random task may start the vehicle 150 m from the source and at any
    offset, so the plume may be first met within tens of metres of it."""
    remap_after_reacquire: bool = True
    """Rule 10: after Reacquire's N_R rectangles, search up-flow near the last LCDP first (True), or resume
    Find-Plume's sweep where it left off (False, the paper's III.D)."""
    remap_after_failed_mapping: bool = True
    """Rule 9: after a failed mapping, search again across the flow near the last detection (True), or
    go on with Find-Plume where it left off (False, the paper's III.B)."""
    estimate_near_m: float = 15.0
    """Rule 4: the detections within this distance of the cluster's most up-flow LCDP-S are the evidence (m)."""
    estimate_band_m: float = 5.0
    """Rule 4: the detections this far down-flow of the tip give the plume's axis (m): the plume
    near the source is narrow there, wider further down (5 m measured best of 3, 5, 8, 12)."""
    estimate_from_track: bool = True
    """Rule 4: move the tip along the plume by what the samples that did not detect say
    (:func:`~plumesim.planner.estimation.upflow_offset_posterior`); False: the tip itself. On the
    logs of seeds 100-139 (100-199 on dynamic_strong) the mean error of the successes fell from
    1.48, 1.45, 1.41 and 1.53 m to 1.32, 1.19, 1.12 and 1.36 m (straight, meander, dynamic,
    dynamic_strong), no success lost (README, "How dual_robust was chosen")."""
    tip_reach_m: float = 1.0
    """Rule 4: how far up-flow of the source the tip of the detections may lie (m): the source's
    own puffs reach up to 1.5 m (the tips measured on those logs lay up to 1.5 m up-flow of it);
    of 0.75, 1 and 1.5 m, 1 m gave the smallest errors with no success lost."""
    tip_half_width_m: float = 2.0
    """Rule 4: a sample this close to the plume's axis (m) would have been in the plume: inside
    the 2.5 m half-width of the detectable plume near the source (2 m against 1, 1.5 and 2.5 m on
    those logs: the narrower bands count too few samples, the wider one its edges)."""
    estimate_memory_s: float = 300.0
    """Rule 4: the samples of the last this many seconds are the evidence (s): on those logs 120 s
    kept little of the gain (none on dynamic_strong), 300 s nearly all of the whole mission's."""
    plume_width_m: float = 5.0
    """Rule 4: the detectable width of the plume near the source (m): a core of 1-2 m and the
    puffs' 1.5 m reach on each side (plumesim.mission.scenarios)."""
    radius_base_m: float = 2.0
    """Rule 4: the stated radius of an estimate whose band saw the whole plume width (m)."""
    radius_per_m: float = 1.0
    """Rule 4: the radius's growth per metre of plume width the band did not see, halved (m/m)."""

    def source_estimators(self) -> tuple[str, ...]:
        return ("robust", *super().source_estimators())

    def validate(self):
        super().validate()
        check_bool(self, "fit_balanced", self.fit_balanced)
        check_nonnegative(self, "fit_min_span_m", self.fit_min_span_m)
        check_range(self, "max_track_offset_deg", self.max_track_offset_deg, 0.0, 180.0, low_open=True)
        check_int(self, "remap_after_losses", self.remap_after_losses, low=1)
        check_positive(self, "remap_side_margin_m", self.remap_side_margin_m)
        check_nonnegative(self, "remap_ignore_near_lcdp_s_m", self.remap_ignore_near_lcdp_s_m)
        check_positive(self, "remap_search_half_width_m", self.remap_search_half_width_m)
        check_range(self, "max_cl_offset_deg", self.max_cl_offset_deg, 0.0, 90.0, low_open=True)
        check_positive(self, "max_cluster_lateral_m", self.max_cluster_lateral_m)
        check_positive(self, "verify_upflow_m", self.verify_upflow_m)
        check_positive(self, "verify_half_width_m", self.verify_half_width_m)
        check_positive(self, "verify_margin_m", self.verify_margin_m)
        check_bool(self, "verify_reuse_sweeps", self.verify_reuse_sweeps)
        check_positive(self, "verify_memory_s", self.verify_memory_s)
        check_nonnegative(self, "verify_band_m", self.verify_band_m)
        check_positive(self, "verify_gap_m", self.verify_gap_m)
        check_int(self, "drift_points", self.drift_points, low=0)
        if self.drift_points == 1:
            raise ConfigError("RobustPlannerConfig.drift_points", self.drift_points, "must be 0 (off) or at least 2")
        check_positive(self, "drift_step_m", self.drift_step_m)
        check_nonnegative(self, "source_gain", self.source_gain)
        check_positive(self, "reference_window_s", self.reference_window_s)
        check_nonnegative(self, "reference_min_distance_m", self.reference_min_distance_m)
        check_positive(self, "estimate_near_m", self.estimate_near_m)
        check_positive(self, "estimate_band_m", self.estimate_band_m)
        check_bool(self, "estimate_from_track", self.estimate_from_track)
        check_bool(self, "remap_after_failed_mapping", self.remap_after_failed_mapping)
        check_bool(self, "remap_after_reacquire", self.remap_after_reacquire)
        check_positive(self, "tip_reach_m", self.tip_reach_m)
        check_positive(self, "tip_half_width_m", self.tip_half_width_m)
        check_positive(self, "estimate_memory_s", self.estimate_memory_s)
        check_positive(self, "plume_width_m", self.plume_width_m)
        check_positive(self, "radius_base_m", self.radius_base_m)
        check_nonnegative(self, "radius_per_m", self.radius_per_m)
