"""The coordinator: behaviours wired by a transition table, and the dual-sensor planner.

The paper coordinates its behaviours by their outcomes (sections II-III); here that wiring is
data: a table ``{(behaviour, outcome): next behaviour}`` that :class:`Coordinator` checks when a
planner is built (every outcome has a target, every target exists, every behaviour is reachable
from the first, no entry is left over). A behaviour that ends hands over in the same cycle: a
detection that ends Track-Out has Track-In's new command on that very cycle. Declare-Source takes
no cycle at all.

``DUAL_TRANSITIONS`` is the seed paper's strategy (section III): Find-Plume (III.A), Track-In
(III.B), Track-Out (III.C), Reacquire-Plume (III.D), Declare-Source (III.E), then the return to
(0, 0) (section IV). Its rows, each with the paper's section, are listed in
docs/guide/planners.md, "Behaviours and the transition table".
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from plumesim.geometry import ConvexArea, rectangle_corners
from plumesim.gnc.guidance import GuidanceCommand
from plumesim.planner.config import PlannerConfig
from plumesim.planner.context import Behaviour, PlannerContext
from plumesim.planner.declare_source import DeclareSource, LcdpSClusterRule, Return
from plumesim.planner.find_plume import FindPlume
from plumesim.planner.frame import PlumeFrame
from plumesim.planner.reacquire import Reacquire
from plumesim.planner.track_in import TrackIn
from plumesim.planner.track_out import TrackOut
from plumesim.planner.types import (
    DECLARE_SOURCE,
    FIND_PLUME,
    REACQUIRE,
    RETURN,
    TRACK_IN,
    TRACK_OUT,
    PlannerInput,
    PlannerLog,
    PlannerOutput,
)

__all__ = ["Coordinator", "BasePlanner", "DualSensorPlanner", "DUAL_TRANSITIONS", "planner_area"]

DUAL_TRANSITIONS: dict[tuple[str, str], str] = {
    (FIND_PLUME, "detected"): TRACK_IN,
    (TRACK_IN, "lost"): TRACK_OUT,
    (TRACK_IN, "mapping_failed"): FIND_PLUME,
    (TRACK_OUT, "detected"): TRACK_IN,
    (TRACK_OUT, "exhausted"): REACQUIRE,
    (REACQUIRE, "detected"): TRACK_IN,
    (REACQUIRE, "detected_lcdp_s"): DECLARE_SOURCE,
    (REACQUIRE, "exhausted"): FIND_PLUME,
    (DECLARE_SOURCE, "declared"): RETURN,
    (DECLARE_SOURCE, "not_declared"): TRACK_IN,
}

# More hand-overs than this in one cycle means the table loops without a behaviour that stays.
_MAX_HANDOVERS = 8


class Coordinator:
    """Behaviours and the table that connects their outcomes, checked on construction.

    Args:
        behaviours: the behaviours, each with a unique name.
        transitions: ``{(behaviour, outcome): next behaviour}``, one entry per outcome.
        initial: the name of the behaviour a mission starts in.

    Raises:
        ValueError: names that are not unique, or a table with an outcome without a target, an
            entry that is no outcome, an unknown target or an unreachable behaviour (each listed).
    """

    def __init__(self, behaviours: Sequence[Behaviour], transitions: Mapping[tuple[str, str], str], initial: str):
        self.behaviours = {b.name: b for b in behaviours}
        """The behaviours by name."""
        if len(self.behaviours) != len(behaviours):
            raise ValueError(f"behaviour names {[b.name for b in behaviours]}: must be unique")
        self.transitions = dict(transitions)
        """``{(behaviour, outcome): next behaviour}``."""
        self.initial = initial
        """The behaviour a mission starts in."""
        self._check()

    def _check(self) -> None:
        problems = []
        if self.initial not in self.behaviours:
            problems.append(f"initial behaviour {self.initial!r} is not one of {sorted(self.behaviours)}")
        expected = {(name, o) for name, b in self.behaviours.items() for o in b.outcomes}
        for key in sorted(expected - self.transitions.keys()):
            problems.append(f"outcome {key[1]!r} of {key[0]!r} has no target")
        for key in sorted(self.transitions.keys() - expected):
            problems.append(f"entry {key} is not an outcome of a behaviour")
        for key, target in self.transitions.items():
            if target not in self.behaviours:
                problems.append(f"entry {key} leads to unknown behaviour {target!r}")
        reached, frontier = {self.initial}, [self.initial]
        while frontier:
            name = frontier.pop()
            for (source, _), target in self.transitions.items():
                if source == name and target not in reached:
                    reached.add(target)
                    frontier.append(target)
        for name in sorted(self.behaviours.keys() - reached):
            problems.append(f"behaviour {name!r} is unreachable from {self.initial!r}")
        if problems:
            raise ValueError("invalid transition table: " + "; ".join(problems))

    def target(self, behaviour: str, outcome: str) -> str:
        """The behaviour that follows an outcome.

        Args:
            behaviour: the name of the behaviour that ended.
            outcome: its outcome.

        Returns:
            The name of the next behaviour.
        """
        return self.transitions[(behaviour, outcome)]


def planner_area(config) -> ConvexArea:
    """The operational area of a planner config in the world: the rectangle ``area_x_m`` x ``area_y_m``
    turned by ``area_rotation_deg`` about the world origin."""
    return ConvexArea(rectangle_corners(config.area_x_m, config.area_y_m, math.radians(config.area_rotation_deg)))


class BasePlanner:
    """What every planner does each cycle: observe, step the active behaviour, hand over on outcomes.

    The behaviours work in the plume frame of ``config.assumed_flow_dir_deg`` (:mod:`plumesim.planner.frame`):
    each input is turned into it, each command, estimate and log record back into the world.

    Args:
        config: the planner's config (its mission brief and parameters).
    """

    strategy = ""
    """The strategy's name (``'dual'``, ``'dual_robust'``, ``'flow'``, ``'blind'``)."""
    uses_flow_sensor = False
    """Whether the planner reads ``PlannerInput.flow_xy`` (only the baseline has a flow sensor)."""

    def __init__(self, config):
        self.log = PlannerLog()
        """Every decision of the mission (``log.to_dict()`` is JSON-ready)."""
        self._take(config)
        self.reset()

    def _take(self, config) -> None:
        self.config = config
        self.frame = PlumeFrame(math.radians(config.assumed_flow_dir_deg))
        self.area = planner_area(config).transformed(self.frame.to_plume)
        """The operational area in the plume frame."""
        self.log.frame = self.frame

    def configure(self, config) -> None:
        """Take ``config`` (a new mission brief: another area, speed, depth or f_dir) and forget the mission.

        The log stays the same object (a recorder that holds it goes on reading it), emptied.

        Args:
            config: the new config, of the planner's config class.

        Raises:
            TypeError: ``config`` is not of the planner's config class.
        """
        if not isinstance(config, type(self.config)):
            raise TypeError(f"config = {config!r}: must be a {type(self.config).__name__}")
        self._take(config)
        self.reset()

    # Subclasses say which behaviours, which table, and how the context starts.
    def _build(self) -> Coordinator:
        raise NotImplementedError

    def _new_context(self) -> PlannerContext:
        raise NotImplementedError

    def _shared_behaviours(
        self, *, record_lcdp_s: bool, forget_on_exhausted: bool = False
    ) -> tuple[FindPlume, Reacquire, Return]:
        """Find-Plume, Reacquire-Plume and Return: one implementation for both strategies."""
        cfg = self.config
        find = FindPlume(
            area=self.area,
            find_offset_up_deg=cfg.find_offset_up_deg,
            find_offset_down_deg=cfg.find_offset_down_deg,
            min_leg_m=cfg.find_min_leg_m,
        )
        reacquire = Reacquire(
            d_r_m=cfg.d_r_m,
            n_r=cfg.n_r,
            min_half_width_m=cfg.reacquire_min_half_width_m,
            record_lcdp_s=record_lcdp_s,
            forget_on_exhausted=forget_on_exhausted,
        )
        return find, reacquire, Return(return_xy=self.frame.to_plume(cfg.return_xy))

    def _base_context(self, **kwargs) -> PlannerContext:
        cfg = self.config
        ctx = PlannerContext(speed_mps=cfg.speed_mps, depth_m=cfg.depth_m, log=self.log, **kwargs)
        ctx.find_mode = cfg.find_start_mode
        return ctx

    def _before_step(self, inp: PlannerInput) -> None:
        """Planner-specific observation (the baseline filters its flow measurement here)."""

    def reset(self) -> None:
        """Forget the mission: a fresh context, fresh behaviours, an empty log."""
        self.log.clear()
        self.coordinator = self._build()
        self.context = self._new_context()
        self._active: Behaviour | None = None
        self._command: GuidanceCommand | None = None
        self._last_time: float | None = None

    @property
    def behaviour(self) -> str | None:
        """The active behaviour's name (None before the first step)."""
        return None if self._active is None else self._active.name

    @property
    def declared(self) -> bool:
        """True once the planner has declared the source."""
        return self.context.source_estimate_xy is not None

    @property
    def source_estimate_xy(self) -> tuple[float, float] | None:
        """The declared source position in the world (None before a declaration)."""
        estimate = self.context.source_estimate_xy
        return None if estimate is None else self.frame.to_world(estimate)

    def step(self, inp: PlannerInput) -> PlannerOutput:
        """One planning cycle (call every 0.1 s, once per chemical sample).

        Args:
            inp: the cycle's observation, in the world frame.

        Returns:
            The guidance command to follow (world frame) and the declaration, if any.

        Raises:
            TypeError: ``inp`` is not a :class:`PlannerInput`.
            ValueError: its time goes back.
        """
        if not isinstance(inp, PlannerInput):
            raise TypeError(f"inp = {inp!r}: must be a PlannerInput")
        if self._last_time is not None and inp.time_s < self._last_time:
            raise ValueError(f"PlannerInput.time_s = {inp.time_s!r}: must not go back (last {self._last_time!r})")
        self._last_time = inp.time_s
        inp = self.frame.input_to_plume(inp)
        ctx = self.context
        ctx.observe(inp)
        self._before_step(inp)
        if self._active is None:
            self._active = self.coordinator.behaviours[self.coordinator.initial]
            self.log.transition(inp.time_s, inp.position_xy, None, self._active.name, "start", "mission start")
            result = self._active.enter(ctx, inp)
        else:
            result = self._active.step(ctx, inp)
        new_command = None
        for _ in range(_MAX_HANDOVERS):
            if result.command is not None:
                new_command = result.command
            if result.outcome is None:
                break
            target = self.coordinator.target(self._active.name, result.outcome)
            self.log.transition(inp.time_s, inp.position_xy, self._active.name, target, result.outcome, result.reason)
            ctx.sub_behaviour = None
            self._active = self.coordinator.behaviours[target]
            result = self._active.enter(ctx, inp)
        else:
            raise RuntimeError(f"more than {_MAX_HANDOVERS} hand-overs in one cycle at t = {inp.time_s}")
        if new_command is not None:
            self._command = self.frame.command_to_world(new_command)
            self.log.command(inp.time_s, self._active.name, ctx.sub_behaviour, self._command)
        return PlannerOutput(
            command=self._command,
            new_command=new_command is not None,
            behaviour=self._active.name,
            declared=self.declared,
            source_estimate_xy=self.source_estimate_xy,
            sub_behaviour=ctx.sub_behaviour,
        )


class DualSensorPlanner(BasePlanner):
    """The modified moth-inspired strategy with two chemical sensors and no flow sensor (section III)."""

    strategy = "dual"
    config_class = PlannerConfig

    def __init__(self, config: PlannerConfig | None = None):
        config = config if config is not None else self.config_class()
        if not isinstance(config, self.config_class):
            raise TypeError(f"config = {config!r}: must be a {self.config_class.__name__}")
        super().__init__(config)

    def _build(self) -> Coordinator:
        cfg = self.config
        find, reacquire, ret = self._shared_behaviours(record_lcdp_s=True, forget_on_exhausted=True)
        track_in, track_out = TrackIn.from_config(cfg), TrackOut(d_o_m=cfg.d_o_m)
        declare = DeclareSource(LcdpSClusterRule(n=cfg.n_d, span_m=cfg.d_d_m, estimator=cfg.source_estimator))
        return Coordinator([find, track_in, track_out, reacquire, declare, ret], DUAL_TRANSITIONS, initial=FIND_PLUME)

    def _new_context(self) -> PlannerContext:
        cfg = self.config
        ctx = self._base_context()
        ctx.flow_dir_rad = 0.0  # f_dir is the plume frame's x axis
        if cfg.initial_cl_dir_deg is not None:
            prior = self.frame.heading_to_plume(math.radians(cfg.initial_cl_dir_deg))
            ctx.reference_dir_rad = ctx.prior_reference_dir_rad = prior
        return ctx
