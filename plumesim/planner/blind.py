"""``blind``: a baseline that declares at once, without sensing, where what it is told makes the source likeliest.

It reads the mission brief (area, prior f_dir) and its own start, never a chemical reading: a
benchmark that this strategy solves gives the source away in its set-up. The random tasks start
the vehicle ``start_distance_m`` down-flow of the source (plumesim.mission.random_geometry), so
the point ``upflow_distance_m`` up the prior f_dir from the start, moved into the area when it
falls outside, is its declaration.
"""

from __future__ import annotations

from plumesim.planner.config import _SharedPlannerFields
from plumesim.planner.context import Behaviour, PlannerContext, Result
from plumesim.planner.declare_source import Return
from plumesim.planner.fsm import BasePlanner, Coordinator
from plumesim.planner.types import DECLARE_SOURCE, RETURN, PlannerInput
from plumesim.validation import check_nonnegative, config

__all__ = ["BlindConfig", "BlindPlanner", "BLIND_TRANSITIONS"]

BLIND_TRANSITIONS = {(DECLARE_SOURCE, "declared"): RETURN}


@config
class BlindConfig(_SharedPlannerFields):
    """The blind baseline: the mission brief (the shared fields) and where it declares."""

    upflow_distance_m: float = 275.0
    """How far up the prior f_dir from its start it declares (m): the middle of the random tasks' start
    distances, 150-400 m (``RandomGeometry.start_distance_m``)."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        self._validate_shared()
        check_nonnegative(self, "upflow_distance_m", self.upflow_distance_m)


class BlindDeclare(Behaviour):
    """Declare on the first cycle, at the start's up-flow point (plume frame: up-flow is -x)."""

    name = DECLARE_SOURCE
    outcomes = ("declared",)

    def __init__(self, *, upflow_distance_m: float, area):
        self.upflow_distance_m = float(upflow_distance_m)
        self.area = area

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        x, y = inp.position_xy
        estimate = self.area.nearest((x - self.upflow_distance_m, y))
        ctx.source_estimate_xy = estimate
        ctx.log.declare(ctx.time_s, estimate, (), 0.0, "blind", estimator="blind", cl_dir_rad=ctx.reference_dir_rad or 0.0)
        return Result(outcome="declared", reason=f"{self.upflow_distance_m:g} m up the prior f_dir from the start, unsensed")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        raise RuntimeError("BlindDeclare is instantaneous: it decides in enter()")


class BlindPlanner(BasePlanner):
    """The blind baseline (module docstring)."""

    strategy = "blind"
    config_class = BlindConfig

    def __init__(self, config: BlindConfig | None = None):
        config = config if config is not None else BlindConfig()
        if not isinstance(config, BlindConfig):
            raise TypeError(f"config = {config!r}: must be a BlindConfig")
        super().__init__(config)

    def _build(self) -> Coordinator:
        declare = BlindDeclare(upflow_distance_m=self.config.upflow_distance_m, area=self.area)
        ret = Return(return_xy=self.frame.to_plume(self.config.return_xy))
        return Coordinator([declare, ret], BLIND_TRANSITIONS, initial=DECLARE_SOURCE)

    def _new_context(self):
        ctx = self._base_context()
        ctx.reference_dir_rad = 3.141592653589793  # up-flow in the plume frame, for the log
        return ctx
