"""One plume flown by several missions at once, in lockstep (a batch's strategies of one seed).

A plume does not feel the vehicles in it: the missions of one task and seed meet the same
particles at the same instants. A :class:`PlumeView` is one mission's handle on a
:class:`~plumesim.fields.plume.LagrangianPlume` that several missions fly. They step their
environments in turn, and the first view to reach a move of the plume makes it for all. So a
batch moves each plume once per move, not once per mission.

Each view keeps what is its mission's own:

- its near set (``plumesim.fields._plume_near``), the particles around its own sensors. The view
  that makes a move gathers them in the step kernel; another finds them by a scan after the move;
- its copy of the current, stepped with every move. A host samples the current at its vehicle
  before its step's move, so one shared current would show a later view the current after
  another's move.

A view's readings and currents are therefore those of a plume of its own, bit for bit
(tests/plumesim/fields/test_shared_plume.py). Views must be made before the plume moves, and each
must reach every move before the plume makes the next. A view two moves behind, a move at another
instant than the plume's, or a query of a view behind the plume's last move raises ``RuntimeError``.
"""

from __future__ import annotations

import copy

from plumesim.fields._plume_clock import move_due
from plumesim.fields._plume_near import NearSet

__all__ = ["PlumeView"]


class PlumeView:
    """One mission's handle on a plume shared in lockstep (module docstring): the field protocol
    (``step``, ``sample``, ``concentration``) with the plume's own numbers."""

    def __init__(self, plume):
        self._plume = plume
        self.flow = copy.deepcopy(plume.flow)
        """This mission's current: a copy of the plume's, stepped with its moves."""
        self.config = plume.config
        self.time = plume.time
        self.step_count = plume.step_count
        self._pending = plume._pending
        self._near = NearSet(plume.config.max_particles, plume._inv_h, plume._cell_box)
        """The particles around this mission's sensors, gathered at each move (invalid until the first)."""

    # ------------------------------------------------------------------ the field protocol
    def reset(self, rng) -> None:
        raise RuntimeError("PlumeView.reset: a view flies its plume as it is; make a new view for a new episode")

    def step(self, dt: float, t: float | None = None) -> None:
        """``LagrangianPlume.step`` for this mission: its clock, and each move made once for all views."""
        move = move_due(self, dt)
        if not move:
            return
        plume = self._plume
        if plume.step_count == self.step_count:  # the first view here makes the move, gathering for itself
            plume.time = self.time
            plume._pending = 0.0
            plume._advance(move, self._near)
        elif plume.step_count == self.step_count + 1 and plume.time == self.time:  # made by another view
            gather = self._near.gather_box(move)
            self._near.valid = False
            if self._near.gathering(gather):
                self._near.index_scan(plume._pos, plume._n, gather)
            self._near.moved()
        else:
            raise RuntimeError(
                f"PlumeView.step: this view is at move {self.step_count} (t = {self.time:g} s) and the shared plume at "
                f"move {plume.step_count} (t = {plume.time:g} s): views must step in lockstep"
            )
        self.flow.step(t=self.time - move, dt=move)
        self.step_count += 1

    def _near_set(self) -> NearSet:
        if self.step_count != self._plume.step_count:
            raise RuntimeError(
                f"PlumeView: queried at move {self.step_count} while the shared plume is at move {self._plume.step_count}: "
                "step this view to the plume's move first (views must step in lockstep)"
            )
        return self._near

    def sample(self, points):
        return self._plume._sample(points, self._near_set())

    def concentration(self, points, radius: float | None = None):
        return self._plume._concentration(points, radius, self._near_set())

    # ------------------------------------------------------------------ what else a host may read
    @property
    def plume(self):
        """The shared plume (its particles, as every view sees them)."""
        return self._plume

    @property
    def n_particles(self) -> int:
        return self._plume.n_particles

    @property
    def frozen(self) -> bool:
        return self._plume.frozen

    def __repr__(self) -> str:
        return f"PlumeView(move {self.step_count}, t = {self.time:g} s, of {self._plume!r})"
