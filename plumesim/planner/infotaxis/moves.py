"""``infotaxis``'s moves: candidate legs a REMUS can fly, and their scores.

A leg is a turn at the autopilot's rate onto one of ``n_headings`` headings (the shorter way, an arc
of the turning circle), then a straight line of one of ``leg_lengths_m``, cut where it would come
closer than ``area_margin_m`` to the area's edge; the guidance flies it as a line without a start
(``LineCommand(start_xy=None)``). Its observation windows are laid along that path. A leg ends at
its length or at the first window whose state (hit or miss) differs from the last one before it:
entering or leaving the plume is where a new leg is chosen. Its outcome is that window (or none),
and a leg is scored by what its outcome is expected to tell per second of flight:

- ``infotaxis``: the mutual information between the outcome and the source's cell, the expected drop
  of the entropy of the belief over cells, over the expected duration (Vergassola, Villermaux and
  Shraiman 2007); the flow direction, its wander and the current's speed are nuisances, averaged
  within a cell;
- ``space_aware``: the expected decrease of ``log2(D + 2^(H - 1) - 1/2)`` (D the expected distance to
  the source, H the entropy, both in cells of ``cell_m``; Loisy and Eloy 2022, their space-aware
  infotaxis) over the expected duration.

The cells are ``cell_m`` squares, coarsened until the scoring particles fill them
(:meth:`~plumesim.planner.infotaxis.belief.ParticleBelief.coarse_cells`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from plumesim.geometry import wrap_angle
from plumesim.planner.infotaxis import _kernels as k
from plumesim.planner.infotaxis.belief import ParticleBelief
from plumesim.planner.infotaxis.config import InfotaxisConfig

__all__ = ["Legs", "Decision", "candidate_legs", "choose_leg"]


@dataclasses.dataclass(frozen=True)
class Legs:
    """The candidate legs from one pose: per heading, its windows and the prefixes its lengths end at."""

    headings: np.ndarray
    """(legs,) plume-frame headings (rad)."""
    cx: np.ndarray
    """(legs, windows) the windows' centres, x (m)."""
    cy: np.ndarray
    volume: np.ndarray
    """(legs, windows) the volume each window sweeps (m^3); 0 past the leg's end."""
    ex: np.ndarray
    """(legs, windows) where each window ends, x (m)."""
    ey: np.ndarray
    ends: tuple[np.ndarray, ...]
    """Per leg, the window counts its lengths end at (increasing)."""
    lengths_m: tuple[np.ndarray, ...]
    """Per leg, the path length (turn and straight) of each of those ends (m)."""


@dataclasses.dataclass(frozen=True)
class Decision:
    """The chosen leg and what the others scored."""

    heading_rad: float
    length_m: float
    score: float
    scores: np.ndarray
    """(legs,) each heading's best score (nan where it had none)."""


def _path_points(x0, y0, psi0, psi, radius, straight, s):
    """Points at path lengths ``s`` along the turn from heading ``psi0`` onto ``psi`` and the straight after it."""
    turn = wrap_angle(psi - psi0)
    sign = 1.0 if turn >= 0.0 else -1.0
    arc = radius * abs(turn)
    cx, cy = x0 - sign * radius * math.sin(psi0), y0 + sign * radius * math.cos(psi0)
    phi = np.minimum(s, arc) / radius
    ax = cx + sign * radius * np.sin(psi0 + sign * phi)
    ay = cy - sign * radius * np.cos(psi0 + sign * phi)
    rest = np.clip(s - arc, 0.0, straight)
    return ax + rest * math.cos(psi), ay + rest * math.sin(psi)


def _arc_end(x0, y0, psi0, psi, radius):
    turn = wrap_angle(psi - psi0)
    px, py = _path_points(x0, y0, psi0, psi, radius, 0.0, np.array([radius * abs(turn)]))
    return float(px[0]), float(py[0]), radius * abs(turn)


def _straight_room(ax, ay, psi, planes, margin) -> float:
    """How far the ray from (ax, ay) along ``psi`` stays at least ``margin`` inside the area (m, >= 0)."""
    ux, uy = math.cos(psi), math.sin(psi)
    room = math.inf
    for nx, ny, o in planes:
        toward = nx * ux + ny * uy
        if toward > 1e-12:
            room = min(room, (o - margin - (nx * ax + ny * ay)) / toward)
    return max(room, 0.0)


def candidate_legs(
    x: float, y: float, heading: float, config: InfotaxisConfig, planes: np.ndarray, area_m2: float
) -> Legs | None:
    """The candidate legs from the nose at (x, y) heading ``heading`` (plume frame): those whose straight part
    has room for the shortest of ``leg_lengths_m`` inside the area's margin; None when no heading has.

    Args:
        x, y, heading: where the sensors are and the vehicle's heading (m, rad).
        config: the strategy's config (headings, lengths, turn rate, margin, window).
        planes: the area's half-planes (:func:`~plumesim.planner.infotaxis.belief.area_planes`).
        area_m2: the cross-section the sensors sweep (m^2).
    """
    cfg = config
    radius, window = cfg.turn_radius_m, cfg.window_m
    lengths = np.asarray(cfg.leg_lengths_m, dtype=float)
    kept, arcs, rooms = [], [], []
    for psi in np.arange(cfg.n_headings) * (2.0 * math.pi / cfg.n_headings):
        ax, ay, arc = _arc_end(x, y, heading, psi, radius)
        room = _straight_room(ax, ay, psi, planes, cfg.area_margin_m)
        if room >= min(lengths[0], lengths[-1] * 0.5) and room > 0.0:
            kept.append(psi)
            arcs.append(arc)
            rooms.append(room)
    if not kept:
        return None
    headings = np.array(kept)
    totals = [arc + np.minimum(lengths, room) for arc, room in zip(arcs, rooms)]
    n_win = max(1, int(math.ceil(max(float(t[-1]) for t in totals) / window)))
    s_centre = (np.arange(n_win) + 0.5) * window
    s_end = (np.arange(n_win) + 1.0) * window
    shape = (len(headings), n_win)
    cx, cy, ex, ey, vol = (np.zeros(shape) for _ in range(5))
    ends, leg_lengths = [], []
    for h, psi in enumerate(headings):
        straight = float(totals[h][-1]) - arcs[h]
        cx[h], cy[h] = _path_points(x, y, heading, psi, radius, straight, s_centre)
        ex[h], ey[h] = _path_points(x, y, heading, psi, radius, straight, s_end)
        n_end = np.maximum(np.ceil(totals[h] / window).astype(np.int64), 1)
        n_end, first = np.unique(n_end, return_index=True)
        ends.append(n_end)
        leg_lengths.append(np.maximum(totals[h][first], window))
        vol[h, : n_end[-1]] = area_m2 * window
    return Legs(headings, cx, cy, vol, ex, ey, tuple(ends), tuple(leg_lengths))


def choose_leg(belief: ParticleBelief, legs: Legs, z0: bool, position_xy, config: InfotaxisConfig) -> Decision:
    """The leg of the highest score (the first of equal ones).

    Args:
        belief: the posterior (scored on ``n_score_particles`` drawn from it).
        legs: the candidates (:func:`candidate_legs`).
        z0: the state of the last window (True: a hit): the outcome is the first window that differs.
        position_xy: where the vehicle is (the space-aware value's distances are from there).
        config: the strategy's config.
    """
    cfg = config
    sx, sy, sth, sg = belief.sample(cfg.n_score_particles)
    n_s = len(sx)
    w = np.full(n_s, 1.0 / n_s)
    p_hit = k.leg_hit_probabilities(sx, sy, sth, sg, legs.cx, legs.cy, legs.volume, 1, belief.model)
    bins, n_bins, size = belief.coarse_cells(sx, sy, cfg.cell_m, cfg.cell_particles)
    space = cfg.score == "space_aware"
    if space:
        scale = 2.0 * math.log2(size / cfg.cell_m)  # bits over cells of cell_m, a density smooth at the coarse size
        now = k.space_value(w, sx, sy, float(position_xy[0]), float(position_xy[1]), bins, n_bins, cfg.cell_m, scale)
    speed = cfg.speed_mps
    n_win = legs.cx.shape[1]
    t_change = (np.arange(n_win) + 1.0) * cfg.window_m / speed
    best = (-math.inf, 0, 0)
    per_heading = np.full(len(legs.headings), np.nan)
    for h in range(len(legs.headings)):
        ends = legs.ends[h]
        info, probs = k.first_change_information(p_hit[h], w, bool(z0), ends, bins, n_bins)
        p_change, p_none = probs[:n_win], probs[n_win:]
        cum = np.cumsum(p_change * t_change)
        duration = cum[ends - 1] + p_none * legs.lengths_m[h] / speed
        if space:
            after = k.first_change_space_value(
                p_hit[h], w, bool(z0), ends, sx, sy, legs.ex[h], legs.ey[h], bins, n_bins, cfg.cell_m, scale
            )
            gain = now - after
        else:
            gain = info
        score = gain / np.maximum(duration, 1e-9)
        j = int(np.argmax(score))
        per_heading[h] = score[j]
        if score[j] > best[0]:
            best = (float(score[j]), h, j)
    score, h, j = best
    return Decision(float(legs.headings[h]), float(legs.lengths_m[h][j]), score, per_heading)
