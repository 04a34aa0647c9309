"""``infotaxis``'s parameters: its plume model, its belief, its moves and its declaration.

The plume model is the strategy's own: its defaults are the nominal values of the random tasks'
plumes (``plumesim.mission.registry``: 100 particles/s, diffusivity (0.02, 0.02, 0.01) m^2/s,
Gaussian puffs of 0.5 m, a 1e-3 g/m^3 threshold, a 1 m source, a current of 0.25-1.0 m/s), and a
mission never reads its own plume's values: a model that is wrong is flown as it is. The
derivation of every number is on the documentation's infotaxis page.
"""

from __future__ import annotations

import math

from plumesim.planner.config import _SharedPlannerFields
from plumesim.validation import (
    ConfigError,
    check_choice,
    check_int,
    check_nonnegative,
    check_positive,
    check_range,
    check_seed,
    check_vector,
    config,
)

__all__ = ["InfotaxisConfig", "SCORES", "VERIFY_PATTERNS"]

SCORES = ("infotaxis", "space_aware")
VERIFY_PATTERNS = ("line", "crossflow")
"""How a concentrated belief is tested before it is declared (``InfotaxisConfig.verify_pattern``)."""
"""How a candidate leg is scored: the expected rate of entropy drop (Vergassola, Villermaux and
Shraiman 2007) or the expected rate of decrease of the space-aware value (Loisy and Eloy 2022)."""


@config
class InfotaxisConfig(_SharedPlannerFields):
    """The Bayesian searcher: a particle belief over the source, a plume model, scored legs, a declaration."""

    # --- the plume model ------------------------------------------------------------------
    model_current_mps: float = 0.5
    """U: the current speed the model assumes (m/s); the random tasks draw 0.25-1.0, whose geometric mean this is."""
    model_diffusivity_m2ps: tuple[float, float] = (0.02, 0.01)
    """(K_h, K_z): the model's horizontal and vertical eddy diffusivities (m^2/s)."""
    model_release_rate_hz: float = 100.0
    """R: particles released per second by the modelled source (1/s)."""
    model_source_strength_gps: float = 1.0
    """Q: tracer released per second (g/s); a particle carries Q / R."""
    model_puff_sigma_m: float = 0.5
    """Standard deviation of the tracer puff a particle carries (m)."""
    model_threshold_gpm3: float = 1e-3
    """The detection threshold the model assumes (g/m^3)."""
    model_source_diameter_m: float = 1.0
    """Diameter of the modelled release volume (m)."""
    model_spread: float = 0.02
    """beta: the instantaneous plume's growth in width past diffusion (shear, strain), as a standard deviation
    per metre down-flow of the source (dimensionless)."""
    wander_deg: float = 6.0
    """The plume's wander about its mean direction (a meander, the current's turns), a standard deviation
    (deg): a hidden state of each hypothesis, so that the windows of one crossing share it."""
    wander_time_s: float = 60.0
    """How long the wander keeps its value (s): the hidden state's Markov chain relaxes to its prior with
    this time constant."""
    wander_states: int = 5
    """Values the hidden wander takes: evenly spaced over +-2 standard deviations, weighted as a Gaussian."""
    false_alarm: float = 0.01
    """epsilon_fa: the least probability of a detection in a window where the model puts no tracer: a hit
    the model cannot explain moves the belief by a bounded factor, not to zero."""
    miss_floor: float = 0.05
    """epsilon_miss: the least probability of a window without a detection where the model is sure of one:
    the plume's gaps and swings; a run of misses in the plume's core is evidence, one miss is not proof."""
    likelihood_power: float = 0.5
    """kappa: each window's likelihood enters the belief raised to this power (a tempered posterior, 1: Bayes'
    rule as it is): below 1 the belief stays wider against the model's own errors."""
    window_m: float = 2.0
    """Length of an observation window (m over ground): the readings of both sensors in it make one
    observation, a hit when either sensor detects in it (readings 0.1 s apart are not independent)."""
    window_points: int = 4
    """Points along a window at which the model's expected particle count is summed."""

    # --- the belief -----------------------------------------------------------------------
    n_particles: int = 2000
    """Particles of the belief over (x, y, flow direction) of the source."""
    direction_halfwidth_deg: float = 15.0
    """The flow direction is believed within this angle of f_dir (deg): the prior is uniform over it."""
    speed_spread: float = 2.0
    """The current's speed is believed within this factor of ``model_current_mps`` either way: the prior is
    uniform in its logarithm (1: the model's speed is taken as known)."""
    resample_ess: float = 0.5
    """Resample when the effective sample size falls below this share of the particles."""
    jitter: float = 0.5
    """The resampled copies' jitter as a share of the kernel bandwidth of Silverman's rule (a regularised
    particle filter), in each particle's flow-aligned frame."""
    jitter_along_m: float = 2.0
    """The jitter along the flow is at most this (m); the explorers make the long moves, checked."""
    jitter_across_m: float = 0.5
    """The jitter across the flow is at most this (m): a hypothesis consistent with a narrow plume's
    crossings stays so."""
    jitter_direction_deg: float = 0.5
    """The jitter in flow direction is at most this (deg): 0.5 deg moves a plume 2.6 m at 300 m."""
    explore_fraction: float = 0.05
    """The share of the particles that a resampling moves farther, as explorers: the belief keeps
    hypotheses beside the ones that the evidence so far favours."""
    explore_scale_m: float = 10.0
    """An explorer moves along its flow direction by a Laplace distance of this scale (m), across it by a
    Gaussian of a quarter of it."""
    explore_direction_deg: float = 3.0
    """An explorer not aimed at the last hit turns its flow direction by a Gaussian of this spread (deg)."""

    redraw_scale_m: float = 30.0
    """A belief drawn again from the hits (:meth:`ParticleBelief.redraw`) puts the source up-flow of a hit by an
    exponential distance of this mean (m)."""
    redraw_width: float = 0.1
    """... and across the flow by a Gaussian of 1 m plus this share of that distance."""

    seed: int = 0
    """Seed of the belief's random numbers (the prior's particles, resampling, moves)."""

    # --- the moves ------------------------------------------------------------------------
    score: str = "infotaxis"
    """'infotaxis' (the expected rate of entropy drop) or 'space_aware' (of the space-aware value)."""
    n_headings: int = 12
    """Candidate leg headings, evenly spaced in the plume frame."""
    leg_lengths_m: tuple[float, ...] = (15.0, 40.0, 100.0)
    """Candidate lengths of a leg's straight part (m), after its turn."""
    min_leg_m: float = 6.0
    """A leg is not ended by a change of the windows' state (entering or leaving the plume) before it has
    flown this far (m)."""
    turn_rate_deg_s: float = 12.0
    """The turn rate the legs' turns are drawn with (deg/s): the autopilot's limit (a 19 m circle at 2 m/s)."""
    area_margin_m: float = 10.0
    """Legs end this far inside the area's edges (m)."""
    n_score_particles: int = 500
    """Particles (drawn from the belief by systematic resampling) on which a decision's legs are scored."""
    cell_m: float = 2.0
    """The belief's cell (m): a leg's information is about the source's cell, the space-aware value counts
    distances in cells and the entropy over cells."""
    cell_particles: int = 8
    """Cells are coarsened (doubled) until the scoring particles average this many per occupied cell, so that
    a cell's outcome is an average over its hypotheses' directions and speeds."""

    # --- the declaration ------------------------------------------------------------------
    declare_radius_m: float = 3.0
    """Declare when ``declare_mass`` of the belief lies within this distance of its estimate (m)."""
    declare_mass: float = 0.9
    """The share of the belief that must lie within ``declare_radius_m`` of the estimate."""
    declare_min_hits: int = 5
    """Hit windows the mission must have seen before it declares."""
    stated_mass: float = 0.9
    """The declaration's stated radius is the radius around the estimate that holds this share of the belief, ..."""
    stated_model_error_m: float = 2.0
    """... and this error of the model's own, added in quadrature (m): the posterior is narrower than the mean
    plume's error (0: the posterior's radius alone)."""
    verify_misses: int = 3
    """Miss windows the vehicle must have flown just up-flow of the estimate before it declares (0: none): the
    model's plume is a mean one, and a posterior concentrated at the vehicle's last hit, with no miss up-flow of
    it, is one that nothing has tested yet. A concentrated belief without them flies a verification leg up-flow
    through the estimate."""
    verify_upflow_m: float = 15.0
    """The band of those misses reaches this far up-flow of the estimate, from 1 m (m)."""
    verify_halfwidth_m: float = 4.0
    """The band's half-width across the belief's flow direction (m)."""
    verify_pattern: str = "crossflow"
    """How a concentrated belief is tested before it is declared: 'line' (a leg up-flow through the estimate,
    until ``verify_misses`` misses lie in the band) or 'crossflow' (passes across the belief's flow direction
    at ``verify_passes_m`` up-flow of the estimate, each ``verify_pass_halfwidth_m`` either side of its axis;
    declared when the belief, updated by them, is still concentrated within ``declare_radius_m`` of it)."""
    verify_passes_m: tuple[float, ...] = (2.0, 8.0)
    """The cross-flow passes' distances up-flow of the estimate (m), flown in this order."""
    verify_pass_halfwidth_m: float = 10.0
    """How far either side of the belief's axis a cross-flow pass reaches (m)."""
    verify_near_m: float = 5.0
    """With 'crossflow': an estimate is declared only when a hit window lies within this distance of it (m; 0:
    no such test); a concentrated belief without one, or whose passes met a hit up-flow of it, is drawn again
    from the hits (:meth:`ParticleBelief.redraw`) and the search goes on."""

    def validate(self):
        self._validate_shared()
        check_positive(self, "model_current_mps", self.model_current_mps)
        check_vector(self, "model_diffusivity_m2ps", self.model_diffusivity_m2ps, 2, nonnegative=True)
        check_positive(self, "model_release_rate_hz", self.model_release_rate_hz)
        check_positive(self, "model_source_strength_gps", self.model_source_strength_gps)
        check_positive(self, "model_puff_sigma_m", self.model_puff_sigma_m)
        check_positive(self, "model_threshold_gpm3", self.model_threshold_gpm3)
        if not self.puff_peak_gpm3 > self.model_threshold_gpm3:
            raise ConfigError(
                "InfotaxisConfig.model_threshold_gpm3",
                self.model_threshold_gpm3,
                f"must be below one puff's peak, Q / (R (2 pi)^1.5 sigma^3) = {self.puff_peak_gpm3:.3g} g/m^3"
                " (the model counts particles within reach of the sensor)",
            )
        check_nonnegative(self, "model_source_diameter_m", self.model_source_diameter_m)
        check_range(self, "model_spread", self.model_spread, 0.0, 1.0)
        check_range(self, "wander_deg", self.wander_deg, 0.0, 45.0)
        check_positive(self, "wander_time_s", self.wander_time_s)
        check_int(self, "wander_states", self.wander_states, low=1, high=15)
        check_range(self, "false_alarm", self.false_alarm, 0.0, 0.5, low_open=True, high_open=True)
        check_range(self, "miss_floor", self.miss_floor, 0.0, 0.5, low_open=True, high_open=True)
        check_range(self, "likelihood_power", self.likelihood_power, 0.0, 1.0, low_open=True)
        check_positive(self, "window_m", self.window_m)
        check_int(self, "window_points", self.window_points, low=1, high=16)
        check_int(self, "n_particles", self.n_particles, low=16)
        check_range(self, "direction_halfwidth_deg", self.direction_halfwidth_deg, 0.0, 90.0, high_open=True)
        check_range(self, "speed_spread", self.speed_spread, 1.0, 10.0)
        check_range(self, "resample_ess", self.resample_ess, 0.0, 1.0, low_open=True)
        check_positive(self, "jitter", self.jitter)
        check_nonnegative(self, "jitter_across_m", self.jitter_across_m)
        check_nonnegative(self, "jitter_direction_deg", self.jitter_direction_deg)
        check_range(self, "explore_fraction", self.explore_fraction, 0.0, 1.0)
        check_positive(self, "explore_scale_m", self.explore_scale_m)
        check_nonnegative(self, "explore_direction_deg", self.explore_direction_deg)
        check_nonnegative(self, "jitter_along_m", self.jitter_along_m)
        check_positive(self, "redraw_scale_m", self.redraw_scale_m)
        check_nonnegative(self, "redraw_width", self.redraw_width)
        check_seed(self, "seed", self.seed)
        check_choice(self, "score", self.score, SCORES)
        check_int(self, "n_headings", self.n_headings, low=3, high=72)
        lengths = self.leg_lengths_m
        if not isinstance(lengths, tuple) or not lengths:
            raise ConfigError("InfotaxisConfig.leg_lengths_m", lengths, "must be a non-empty tuple of lengths (m)")
        check_vector(self, "leg_lengths_m", lengths, len(lengths), nonnegative=True)
        if any(b <= a for a, b in zip(lengths, lengths[1:])) or lengths[-1] <= 0:
            raise ConfigError("InfotaxisConfig.leg_lengths_m", lengths, "must increase, the last > 0")
        check_nonnegative(self, "min_leg_m", self.min_leg_m)
        check_positive(self, "turn_rate_deg_s", self.turn_rate_deg_s)
        check_nonnegative(self, "area_margin_m", self.area_margin_m)
        check_int(self, "n_score_particles", self.n_score_particles, low=8)
        check_positive(self, "cell_m", self.cell_m)
        check_int(self, "cell_particles", self.cell_particles, low=1)
        check_positive(self, "declare_radius_m", self.declare_radius_m)
        check_range(self, "declare_mass", self.declare_mass, 0.0, 1.0, low_open=True, high_open=True)
        check_int(self, "declare_min_hits", self.declare_min_hits, low=0)
        check_range(self, "stated_mass", self.stated_mass, 0.0, 1.0, low_open=True, high_open=True)
        check_nonnegative(self, "stated_model_error_m", self.stated_model_error_m)
        check_int(self, "verify_misses", self.verify_misses, low=0)
        check_positive(self, "verify_upflow_m", self.verify_upflow_m)
        if not self.verify_upflow_m > 1.0:
            raise ConfigError(
                "InfotaxisConfig.verify_upflow_m", self.verify_upflow_m, "must be > 1 (the band starts 1 m up-flow)"
            )
        check_positive(self, "verify_halfwidth_m", self.verify_halfwidth_m)
        check_choice(self, "verify_pattern", self.verify_pattern, VERIFY_PATTERNS)
        passes = self.verify_passes_m
        if not isinstance(passes, tuple) or not passes:
            raise ConfigError("InfotaxisConfig.verify_passes_m", passes, "must be a non-empty tuple of distances (m)")
        check_vector(self, "verify_passes_m", passes, len(passes), nonnegative=True)
        check_positive(self, "verify_pass_halfwidth_m", self.verify_pass_halfwidth_m)
        check_nonnegative(self, "verify_near_m", self.verify_near_m)

    @property
    def puff_peak_gpm3(self) -> float:
        """The concentration at the centre of one particle's puff (g/m^3)."""
        mass = self.model_source_strength_gps / self.model_release_rate_hz
        return mass / ((2.0 * math.pi) ** 1.5 * self.model_puff_sigma_m**3)

    @property
    def detection_radius_m(self) -> float:
        """r_d: how close to a sensor one particle's puff reads above the threshold (m)."""
        ratio = self.puff_peak_gpm3 / self.model_threshold_gpm3
        return self.model_puff_sigma_m * math.sqrt(2.0 * math.log(ratio))

    @property
    def turn_radius_m(self) -> float:
        """The radius of the legs' turns at the mission speed (m)."""
        return self.speed_mps / math.radians(self.turn_rate_deg_s)
