"""Configuration of the two planners and of the baseline's flow sensor.

Every number the seed paper (Tian, Li and Zhang 2015) gives is a default here, with the
paper's symbol in the field docstring; the values it leaves open are chosen, justified and
marked "(paper silent)". Angles are written in degrees at this edge (``theta_tr_deg``) and
converted to radians by the properties the behaviours read.

Sign convention, written once (paper_parameters.md, sign note). The paper's headings are
NED-style: a positive offset turns toward the vehicle's *starboard* side. plumesim's world is
z up with headings counter-clockwise from +x, so a paper offset ``theta`` from a reference
direction ``ref`` is the world heading ``ref - theta``. Track-In-to-Right (``theta_TR = +25``
deg) therefore heads ``CL_dir - 25 deg`` and carries the vehicle from the port side of the
centreline to its starboard side; Track-In-to-Left heads ``CL_dir + 25 deg``.
"""

from __future__ import annotations

import dataclasses
import math

from plumesim.planner.estimation import SOURCE_ESTIMATORS
from plumesim.validation import (
    ConfigError,
    check_choice,
    check_int,
    check_interval,
    check_nonnegative,
    check_positive,
    check_range,
    check_vector,
    config,
)

__all__ = ["PlannerConfig", "FlowMothConfig", "FlowSensorConfig"]


def _check_reacquire_covers_lcdp(cfg, *offsets_deg: float) -> None:
    """Section III.C-D: D_O > D_T sin(theta) and D_R > D_T cos(theta) for every Track-In offset."""
    for theta_deg in offsets_deg:
        theta = math.radians(theta_deg)
        need_o = cfg.d_t_m * abs(math.sin(theta))
        if not cfg.d_o_m > need_o:
            raise ConfigError(
                f"{type(cfg).__name__}.d_o_m", cfg.d_o_m, f"must be > D_T * |sin(theta)| = {need_o:.3g} m (section III.C)"
            )
        need_r = cfg.d_t_m * abs(math.cos(theta))
        if not cfg.d_r_m > need_r:
            raise ConfigError(
                f"{type(cfg).__name__}.d_r_m", cfg.d_r_m, f"must be > D_T * |cos(theta)| = {need_r:.3g} m (section III.D)"
            )


@dataclasses.dataclass(frozen=True, kw_only=True)
class _SharedPlannerFields:
    """The fields both planners share: the same idea, the same name, the same default."""

    # --- mission (section IV) -----------------------------------------------------------
    area_x_m: tuple[float, float] = (0.0, 500.0)
    """Operational area [X_min, X_max] (m), sections II and IV."""
    area_y_m: tuple[float, float] = (-250.0, 250.0)
    """Operational area [Y_min, Y_max] (m), sections II and IV."""
    area_rotation_deg: float = 0.0
    """The area is the rectangle ``area_x_m`` x ``area_y_m`` turned by this angle about the world origin (deg, CCW)."""
    assumed_flow_dir_deg: float = 0.0
    """f_dir, the assumed direction of plume development (deg, world CCW from +x): the plume frame's
    x axis (III.A), in which every rule works (plumesim.planner.frame). The flow baseline steers by
    its measured flow and lays out the area in this frame."""
    speed_mps: float = 2.0
    """Commanded speed v_c (m/s), constant in every behaviour (sections III.A, IV)."""
    depth_m: float = 10.0
    """Commanded depth (m, positive down); the mission runs at one depth."""
    return_xy: tuple[float, float] = (0.0, 0.0)
    """Where the vehicle goes after declaring the source (m), section IV."""
    sample_rate_hz: float = 10.0
    """f: chemical sensor sampling frequency (Hz), section IV. The planner is called once per sample."""

    # --- Find-Plume (sections II, III.A) -----------------------------------------------
    find_offset_up_deg: float = 80.0
    """Movement direction relative to the up-flow direction during up-flow search (deg), section IV: 80 deg."""
    find_offset_down_deg: float = 80.0
    """Movement direction relative to the down-flow direction during down-flow search (deg); paper silent: the mirror of the up-flow value."""
    find_start_mode: str = "up"
    """'up' or 'down': the search starts up-flow (the first detection of section IV implies it)."""
    find_min_leg_m: float = 40.0
    """Find-Plume switches between up- and down-flow search where the area across the flow is
    shorter than this, or a leg between two reversals is (m), as well as at the area's up- and
    down-flow ends (paper silent: its area is a rectangle along f_dir, whose width across the flow
    never shrinks). Two turning circles."""

    # --- Track-In, Track-Out (sections III.B-C) ----------------------------------------
    d_t_m: float = 5.0
    """D_T: Track-In distance without detection before Track-Out; the LCDP is saved (m), section IV."""
    d_o_m: float = 15.0
    """D_O > D_T sin(theta): Track-Out distance without detection before Reacquire (m); section IV prints it as 'D_T=15 m'."""

    # --- Reacquire-Plume (section III.D) ------------------------------------------------
    d_r_m: float = 20.0
    """D_R > D_T cos(theta): along-centreline length of the search rectangle (m); paper silent on the value.

    The rectangle starts where Track-Out ended, about D_T cos(theta) = 4.5 m up-flow of the LCDP,
    and reaches D_R down-flow of that, so D_R = 20 m puts its down-flow edge about 15 m past the
    LCDP. Its legs must be long next to the REMUS turning diameter (~10-15 m): shorter legs are cut
    by the turns and the pattern degenerates into a circle."""
    reacquire_min_half_width_m: float = 7.5
    """Smallest cross half-width of the rectangle (m): about one REMUS turning radius; paper silent."""
    n_r: int = 2
    """N_R: rectangles flown without detection before Find-Plume; paper silent (two laps: one lap of an intermittent plume can miss)."""

    def _validate_shared(self) -> None:
        check_interval(self, "area_x_m", self.area_x_m)
        check_interval(self, "area_y_m", self.area_y_m)
        check_range(self, "area_rotation_deg", self.area_rotation_deg, -360.0, 360.0)
        check_range(self, "assumed_flow_dir_deg", self.assumed_flow_dir_deg, -360.0, 360.0)
        check_positive(self, "speed_mps", self.speed_mps)
        check_nonnegative(self, "depth_m", self.depth_m)
        check_vector(self, "return_xy", self.return_xy, 2)
        check_positive(self, "sample_rate_hz", self.sample_rate_hz)
        check_range(self, "find_offset_up_deg", self.find_offset_up_deg, 0.0, 180.0, low_open=True, high_open=True)
        check_range(self, "find_offset_down_deg", self.find_offset_down_deg, 0.0, 180.0, low_open=True, high_open=True)
        check_choice(self, "find_start_mode", self.find_start_mode, ("up", "down"))
        check_positive(self, "find_min_leg_m", self.find_min_leg_m)
        check_positive(self, "d_t_m", self.d_t_m)
        check_positive(self, "d_o_m", self.d_o_m)
        check_positive(self, "d_r_m", self.d_r_m)
        check_positive(self, "reacquire_min_half_width_m", self.reacquire_min_half_width_m)
        check_int(self, "n_r", self.n_r, low=1)


@config
class PlannerConfig(_SharedPlannerFields):
    """The dual-sensor moth-inspired planner (seed paper, sections III and IV)."""

    initial_cl_dir_deg: float | None = None
    """A prior CL_dir (deg, world); None runs the adaptive plume-mapping sub-behaviour (III.B)."""
    d_f_m: float = 10.0
    """D_F: mapping, distance outside the plume before reversing (m), section IV."""
    mapping_reentry_limit_m: float = 120.0
    """Mapping gives up (back to Find-Plume) after this distance without re-entering the plume (m); paper silent."""
    theta_tr_deg: float = 25.0
    """theta_TR > 0: Track-In-to-Right offset from CL_dir (deg, paper/NED sign: world heading CL_dir - 25 deg)."""
    theta_tl_deg: float = -25.0
    """theta_TL < 0: Track-In-to-Left offset from CL_dir (deg, paper/NED sign: world heading CL_dir + 25 deg)."""
    window_s: float = 5.0
    """s: length of the window of sensor comparisons (s), section IV."""
    partial_window: str = "count"
    """What the side test does before its window holds s f readings (paper silent on the first s
    seconds after an activation, III.B: the vehicle "starts recording sensor readings ... for s
    seconds", and once it "remains in these behaviors over s seconds" keeps the most recent s
    seconds). 'count': the readings recorded so far are counted against the full window's
    threshold [(s f)/p_T], so a decision needs more than 30 agreeing readings, 6.2 m of the
    10 m Tr_s, whatever the fill; 'wait': no decision until the window is full. Measured on
    seeds 0-19 of meander (MuJoCo vehicle): 'wait' succeeds 10 times, 'count' 16 (README)."""
    p_t: float = 50.0 / 30.0
    """p_T, 1 < p_T < 2: a side is decided when the count exceeds [(s f)/p_T] = 30 of 50 (section IV)."""
    n_fit: int = 4
    """n >= 4: the most recent points of L_T fitted by least squares (eq. 3), section IV."""
    n_d: int = 4
    """N_D: LCDP-Ss in the cluster, counting the most-left one itself (eq. 5-6 use 'the four LCDP-S')."""
    d_d_m: float = 20.0
    """D_D: the cluster's largest local-x span for a declaration (m), section IV."""
    source_estimator: str = "eq56"
    """Section III.E's two estimates of the source from the N_D LCDP-S: 'eq56' (x_min and the
    mid-range of y in the local frame, eq. 5-6, the paper's runs) or 'most_left' ("the most left
    of the LCDP-S in the local coordinate system")."""

    def validate(self):
        self._validate_shared()
        check_choice(self, "source_estimator", self.source_estimator, self.source_estimators())
        if self.initial_cl_dir_deg is not None:
            check_range(self, "initial_cl_dir_deg", self.initial_cl_dir_deg, -360.0, 360.0)
        check_positive(self, "d_f_m", self.d_f_m)
        check_positive(self, "mapping_reentry_limit_m", self.mapping_reentry_limit_m)
        check_range(self, "theta_tr_deg", self.theta_tr_deg, 0.0, 90.0, low_open=True, high_open=True)
        check_range(self, "theta_tl_deg", self.theta_tl_deg, -90.0, 0.0, low_open=True, high_open=True)
        check_positive(self, "window_s", self.window_s)
        check_range(self, "p_t", self.p_t, 1.0, 2.0, low_open=True, high_open=True)
        check_choice(self, "partial_window", self.partial_window, ("count", "wait"))
        check_int(self, "n_fit", self.n_fit, low=4)
        check_int(self, "n_d", self.n_d, low=2)
        check_positive(self, "d_d_m", self.d_d_m)
        if self.window_samples < 2:
            raise ConfigError("PlannerConfig.window_s", self.window_s, "must hold at least 2 samples at sample_rate_hz")
        _check_reacquire_covers_lcdp(self, self.theta_tr_deg, self.theta_tl_deg)

    def source_estimators(self) -> tuple[str, ...]:
        """The allowed values of ``source_estimator``."""
        return tuple(SOURCE_ESTIMATORS)

    @property
    def window_samples(self) -> int:
        """s f: the number of readings in the side-test window."""
        return int(round(self.window_s * self.sample_rate_hz))


@config
class FlowMothConfig(_SharedPlannerFields):
    """The flow-sensor moth-inspired baseline (Li et al. 2006, as section II of the seed paper summarises it).

    Every field it shares with :class:`PlannerConfig` has the same name and default (area,
    speed, Find-Plume offsets, D_T, D_O, D_R, N_R), so that the two strategies differ only where
    Li et al. differ: the direction reference is the measured flow, Track-In keeps a fixed
    offset, and Declare-Source clusters LCDPs.
    """

    track_in_offset_deg: float = 25.0
    """Delta psi_Track-In of eq. 1 (deg, magnitude): up-flow with this offset toward the side being crossed.

    The seed paper does not repeat Li et al.'s value; it is set equal to the dual planner's
    theta_TR so that the comparison isolates the direction reference."""
    track_out_offset_deg: float = 90.0
    """Delta psi_Track-Out of eq. 2 (deg, magnitude): cross-flow back toward the plume, as the dual planner's Track-Out."""
    n_declare: int = 3
    """Declare-Source: the most up-flow LCDPs that must cluster (Farrell, Pang and Li: the first three)."""
    declare_span_m: float = 4.0
    """Declare-Source: their largest along-flow span (m) (Farrell, Pang and Li: within 4 m)."""
    flow_filter_tau_s: float = 5.0
    """Time constant of the first-order filter on the measured current (s); paper silent (an ADCP is averaged)."""
    min_flow_speed_mps: float = 0.02
    """Below this filtered speed the flow direction is kept from before (m/s): it is undefined at rest."""
    replan_threshold_deg: float = 5.0
    """A line command is re-issued when the filtered flow direction moves this far from the one it was built on (deg)."""

    def validate(self):
        self._validate_shared()
        check_range(self, "track_in_offset_deg", self.track_in_offset_deg, 0.0, 90.0, high_open=True)
        check_range(self, "track_out_offset_deg", self.track_out_offset_deg, 0.0, 180.0, low_open=True, high_open=True)
        check_int(self, "n_declare", self.n_declare, low=2)
        check_positive(self, "declare_span_m", self.declare_span_m)
        check_positive(self, "flow_filter_tau_s", self.flow_filter_tau_s)
        check_nonnegative(self, "min_flow_speed_mps", self.min_flow_speed_mps)
        check_range(self, "replan_threshold_deg", self.replan_threshold_deg, 0.0, 90.0, low_open=True)
        _check_reacquire_covers_lcdp(self, self.track_in_offset_deg)


@config
class FlowSensorConfig:
    """The baseline's flow sensor (an ADCP-like current meter): measured = true + bias + white noise.

    The host (kinematic harness, dm_control task) applies it to the true current at the
    vehicle; the baseline planner only ever sees the measurement.
    """

    noise_std_mps: float = 0.02
    """Standard deviation of the white noise on each horizontal component (m/s)."""
    bias_xy_mps: tuple[float, float] = (0.0, 0.0)
    """Constant bias added to the measured (x, y) current (m/s)."""

    def validate(self):
        check_nonnegative(self, "noise_std_mps", self.noise_std_mps)
        check_vector(self, "bias_xy_mps", self.bias_xy_mps, 2)
