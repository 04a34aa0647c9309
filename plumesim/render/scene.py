"""What a mission video draws into the MuJoCo scene besides the model: plume particles, trail, markers.

The model itself (hull, turning propeller, moving fins, seabed) comes from ``mjv_updateScene``;
after it, :class:`SceneDecorator` appends user geoms to the ``mjvScene``: the plume's particles
(a bounded, temporally stable subsample, coloured and sized by the concentration a sensor would
read there, or by age), the vehicle's trail coloured by the planner behaviour
(``plumesim.mission.log.BEHAVIOUR_COLOURS``), the detections, the centreline points L_T, the LCDP-S,
the estimated centreline, the declared and the true source, and, for a planner that keeps a
posterior over the source (``infotaxis``), its heaviest hypotheses on the map views. Sizes are per view
(:class:`ViewStyle`): what reads as a dot in the overview would hide the vehicle in the chase view.

The particles' stable subsample and colours are :mod:`plumesim.render.particles`, re-exported here.
:class:`MissionTrace` is what the video remembers of the mission between frames (trail and
detections, decimated to bounded counts); the planner's own log gives the rest.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from matplotlib.colors import to_rgba

from plumesim.geometry import area_corners
from plumesim.mission.log import BEHAVIOUR_COLOURS
from plumesim.planner.types import PlannerLog
from plumesim.render.config import RenderConfig
from plumesim.render.geoms import GEOM, GeomWriter, SphereBlock
from plumesim.render.interfaces import ParticlePlume
from plumesim.render.particles import colour_lut, log_fraction, particle_keys, plume_particle_keys, stable_subsample
from plumesim.vehicle.sensors import sensed_concentration

__all__ = [
    "ViewStyle",
    "MissionTrace",
    "SceneDecorator",
    "particle_keys",
    "stable_subsample",
    "colour_lut",
    "log_fraction",
    "centreline_of",
    "planner_belief",
]


TRUE_SOURCE_RGBA = (1.0, 0.84, 0.0, 1.0)
DECLARED_RGBA = (0.95, 0.1, 0.1, 1.0)
LCDP_S_RGBA = (1.0, 0.25, 0.25, 1.0)
LT_POINT_RGBA = (0.2, 0.95, 1.0, 1.0)
CENTRELINE_RGBA = (0.2, 0.95, 1.0, 0.9)
DETECTION_RGBA = (0.85, 0.92, 1.0, 1.0)
VEHICLE_MARK_RGBA = (1.0, 1.0, 1.0, 1.0)
AREA_RGBA = (0.8, 0.8, 0.8, 0.8)
CASING_RGBA = (0.05, 0.05, 0.08, 1.0)
PARTICLE_EMISSION = 0.35
"""Particles glow a little, like a fluorescent dye: they read in the shadowed side of the light too."""
MAX_LT_POINTS = 200
"""The most recent centreline points L_T drawn (a mission logs a few tens; the scene has room for these)."""
BELIEF_RGBA = (0.75, 0.35, 1.0, 1.0)
"""The posterior's hypotheses: violet, their opacity the weight's share of the heaviest one's."""
MAX_BELIEF_POINTS = 200
"""The heaviest hypotheses of a posterior drawn on the map views."""
CENTRELINE_HALF_LENGTH_M = 700.0
"""Half-length of the drawn centreline: it crosses the whole 500 m area from any fit inside it."""


@dataclasses.dataclass(frozen=True)
class ViewStyle:
    """How one view draws the decorations: sizes (m; px for lines), and where."""

    particle_radius_m: float
    marker_radius_m: float
    """LCDP-S and the true source's sphere; the L_T points are 0.6 of it."""
    detection_radius_m: float
    line_width_px: float
    vehicle_arrow_m: float | None
    """Length of a heading arrow over the vehicle (where the hull is a few pixels); None: none."""
    map_z_m: float | None
    """Height at which the trail and markers are drawn (a map layer above the plume, for the
    orthographic views from above); None: at the depth where they are."""
    trail_drop_m: float
    """How far below the vehicle's path its trail is drawn in a view with depth (m): the trail
    runs under the hull and the propeller instead of through them."""
    beacons: bool
    """Vertical lines from seabed to surface over the true and the declared source (found from afar)."""
    local_particles: bool
    """Draw the particles near the vehicle (following views) instead of the whole plume's subsample."""
    area_outline: bool
    """Outline the operational area and the success radius (the overview)."""
    near_clear_m: float = 0.0
    """Particles closer than this to the camera are not drawn (m): between the chase camera and
    the vehicle a 5 cm particle would cover a tenth of the view."""


MAP_Z_M = 1.0
"""The map layer of the views from above: just over the water surface (z = 0), above every particle."""


def _styles(cfg: RenderConfig) -> dict[str, ViewStyle]:
    return {
        "overview": ViewStyle(cfg.particle_radius_overview_m, 3.0, 1.0, 4.0, 16.0, MAP_Z_M, 0.0, False, False, True),
        "topdown": ViewStyle(cfg.particle_radius_topdown_m, 1.0, 0.35, 2.5, 4.0, MAP_Z_M, 0.0, False, True, False),
        # No detection dots in the chase view: the newest would sit on the vehicle, hiding its propeller.
        "chase": ViewStyle(cfg.particle_radius_chase_m, 0.15, 0.0, 2.0, None, None, 0.8, True, True, False, 1.5),
    }


# ---------------------------------------------------------------------------------------
# The mission so far
# ---------------------------------------------------------------------------------------


class _Decimated:
    """Points kept at a spacing, at most ``limit`` of them: past it every other one is dropped."""

    def __init__(self, spacing_m: float, limit: int, width: int):
        self.spacing_m = float(spacing_m)
        self.limit = int(limit)
        self.points = np.empty((0, width))
        self._n = 0
        self._buf = np.empty((max(16, limit + 1), width))
        self.labels: list = []

    def add(self, point, label=None, force: bool = False) -> None:
        if self._n and not force:
            if math.dist(self._buf[self._n - 1, :3], point[:3]) < self.spacing_m:
                return
        self._buf[self._n] = point
        self.labels.append(label)
        self._n += 1
        if self._n > self.limit:
            keep = np.r_[np.arange(0, self._n - 1, 2), self._n - 1]  # every other, and always the newest
            self._buf[: len(keep)] = self._buf[keep]
            self.labels = [self.labels[i] for i in keep]
            self._n = len(keep)
            self.spacing_m *= 2.0  # new points come at the spacing the kept ones now have
        self.points = self._buf[: self._n]

    def __len__(self) -> int:
        return self._n


class MissionTrace:
    """The trail (position and behaviour) and the detections of the mission so far, at bounded counts.

    Args:
        config: the trail's and the detections' spacing and counts; None for the default.
    """

    def __init__(self, config: RenderConfig | None = None):
        cfg = config if config is not None else RenderConfig()
        self._trail = _Decimated(cfg.trail_spacing_m, cfg.trail_max_points, 3)
        self._detections = _Decimated(cfg.detection_spacing_m, cfg.max_detections, 3)
        self.position = np.full(3, np.nan)
        """The vehicle's last recorded position (m); NaN before the first record."""
        self.heading_rad = 0.0
        """The vehicle's last recorded heading (rad)."""
        self.behaviour: str | None = None
        """The planner's last recorded behaviour, or None."""

    def record(self, position_xyz, heading_rad: float, behaviour: str | None, detected: bool) -> None:
        """Record one control step.

        Args:
            position_xyz: where the vehicle is (m).
            heading_rad: its heading (rad).
            behaviour: the behaviour it flies; None for none.
            detected: whether a sensor detects.
        """
        p = np.asarray(position_xyz, dtype=float)
        self.heading_rad = float(heading_rad)
        changed = behaviour != self.behaviour
        # A behaviour change always makes a trail point, so each colour starts where it did.
        self._trail.add(p, behaviour, force=changed)
        if detected:
            self._detections.add(p)
        self.position = p.copy()
        self.behaviour = behaviour

    @property
    def trail_xyz(self) -> np.ndarray:
        """The trail's points, ``(n, 3)`` (m)."""
        return self._trail.points

    @property
    def trail_behaviours(self) -> list:
        """The behaviour at each trail point."""
        return self._trail.labels

    @property
    def detections_xyz(self) -> np.ndarray:
        """Where a sensor detected, ``(n, 3)`` (m)."""
        return self._detections.points


def centreline_of(planner_log: PlannerLog) -> tuple[tuple[float, float], float] | None:
    """The latest centreline estimate of a planner's log.

    Eq. 3 fits the most recent ``n_points`` of L_T, so the line passes through their centroid
    (plumesim.planner.estimation.fit_centreline); CL_dir (eq. 4) is the planner's reference
    direction after the fit, which the log records.

    Args:
        planner_log: the planner's log.

    Returns:
        ``(a point on the line, CL_dir in rad)``; None before the first estimate.
    """
    estimates = planner_log.cl_estimates
    if not estimates:
        return None
    last = estimates[-1]
    points = [p["position_xy"] for p in planner_log.lt_points if p["time_s"] <= last["time_s"] + 1e-9]
    n = max(1, min(int(last["n_points"]), len(points)))
    if not points:
        return None
    through = np.mean(np.asarray(points[-n:], dtype=float), axis=0)
    return (float(through[0]), float(through[1])), math.radians(last["cl_dir_deg"])


def planner_belief(policy):
    """The posterior of a policy's planner as ``(xy (n, 2), weight (n,))`` in the world, for planners that keep one
    (``belief_world``); None for the others and for no policy."""
    belief_world = getattr(getattr(policy, "planner", None), "belief_world", None)
    return None if belief_world is None else belief_world()


def _rgba(name, alpha: float = 1.0) -> np.ndarray:
    return np.asarray(to_rgba(name, alpha), dtype=np.float32)


class SceneDecorator:
    """Adds the plume, the trail and the markers to a view's scene (see the module docstring).

    Args:
        config: the video's RenderConfig.
        source_xyz: the true source (the scenario's; the planner never sees it).
        success_radius_m: drawn as a ring around the true source in the overview.
        sensing_radius_m: the sensors' sensing sphere: a particle's colour is the concentration in it.
        depth_m: the mission depth, where the 2-D markers are drawn.
        area_xy: the operational area, outlined in the overview: ranges ((x0, x1), (y0, y1)) or its corners (n, 2).
        seabed_z_m: the source beacon's lower end (m).
        surface_z_m: its upper end (m).
    """

    def __init__(
        self,
        config: RenderConfig,
        *,
        source_xyz,
        success_radius_m: float,
        sensing_radius_m: float | None,
        depth_m: float,
        area_xy=((0.0, 500.0), (-250.0, 250.0)),
        seabed_z_m: float = -30.0,
        surface_z_m: float = 0.0,
    ):
        self.config = config
        self.styles = _styles(config)
        self.source_xyz = np.asarray(source_xyz, dtype=float)
        self.success_radius_m = float(success_radius_m)
        self.sensing_radius_m = sensing_radius_m
        self.marker_z = -abs(float(depth_m))
        self.area_xy = area_corners(area_xy)
        self.seabed_z_m = float(seabed_z_m)
        self.surface_z_m = float(surface_z_m)
        self._lut = colour_lut()
        self._behaviour_rgba = {name: _rgba(c) for name, c in BEHAVIOUR_COLOURS.items()}
        self._particles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._blocks: dict[int, SphereBlock] = {}
        self.dropped_geoms = 0

    # ------------------------------------------------------------------- particles
    def prepare_particles(self, plume, vehicle_xyz, views) -> None:
        """Pick and colour this frame's particles once for the views to be decorated; call before :meth:`decorate`.

        Args:
            plume: the plume (its particles are drawn where it has them).
            vehicle_xyz: the vehicle's position (m): the chase view draws the particles near it.
            views: the views this frame will decorate.
        """
        self._particles = {}
        if not self.config.draw_plume or not isinstance(plume, ParticlePlume):
            return
        positions = plume.positions
        if len(positions) == 0:
            return
        keys = plume_particle_keys(plume)
        cfg = self.config
        wanted = {"local" if self.styles[v].local_particles else "global" for v in views}
        picks = {}
        if "global" in wanted:
            picks["global"] = stable_subsample(keys, cfg.max_particles_overview)
        if "local" in wanted:
            local = np.sum((positions - np.asarray(vehicle_xyz)) ** 2, axis=1) < cfg.local_radius_m**2
            picks["local"] = stable_subsample(keys, cfg.max_particles_local, local)
        for name, idx in picks.items():
            pts = np.ascontiguousarray(positions[idx], dtype=float)
            if cfg.particle_colour_by == "concentration":
                value = sensed_concentration(plume, pts, self.sensing_radius_m)
                frac = log_fraction(value, *cfg.colour_range_gpm3)
            else:
                lo, hi = cfg.age_range_s
                frac = np.clip((np.asarray(plume.ages)[idx] - lo) / (hi - lo), 0.0, 1.0)
            rgba = self._lut[np.rint(frac * (len(self._lut) - 1)).astype(int)].copy()
            rgba[:, 3] = cfg.particle_alpha
            self._particles[name] = (pts, frac, rgba)

    # ------------------------------------------------------------------- the scene
    def decorate(self, scene, view: str, trace: MissionTrace, planner_log=None, declared_xy=None, belief=None) -> None:
        """Append a view's decorations to its scene, right after ``mjv_updateScene``.

        Args:
            scene: the view's ``mjvScene``.
            view: the view's name (``"chase"``, ``"topdown"``, ``"overview"``, ...).
            trace: the mission's trail and detections.
            planner_log: the planner's log, whose markers are drawn; None for none.
            declared_xy: the declared source; None before a declaration.
            belief: a posterior's hypotheses ``(xy (n, 2), weight (n,))`` in the world, drawn on the map
                views (at most :data:`MAX_BELIEF_POINTS`, the heaviest); None for none.
        """
        style = self.styles[view]
        chosen = self._particles.get("local" if style.local_particles else "global")
        if chosen is not None:
            pts, frac, rgba = chosen
            if style.near_clear_m > 0:
                far = np.sum((pts - np.asarray(scene.camera[0].pos)) ** 2, axis=1) > style.near_clear_m**2
                pts, frac, rgba = pts[far], frac[far], rgba[far]
            block = self._blocks.get(id(scene))
            if block is None:
                block = self._blocks[id(scene)] = SphereBlock(scene, emission=PARTICLE_EMISSION)
            # Radius grows with concentration: 0.6x at the bottom of the colour scale, 1.4x at its top.
            block.write(pts, style.particle_radius_m * (0.6 + 0.8 * frac), rgba)
        out = GeomWriter(scene)
        if belief is not None and style.map_z_m is not None:
            self._belief(out, style, *belief)
        self._markers(out, style, planner_log, declared_xy)
        self._trail(out, style, trace)
        if style.vehicle_arrow_m is not None and np.all(np.isfinite(trace.position)):
            self._vehicle_arrow(out, style, trace)
        self.dropped_geoms += out.dropped

    def _trail(self, out: GeomWriter, style: ViewStyle, trace: MissionTrace) -> None:
        pts = trace.trail_xyz
        labels = trace.trail_behaviours
        if len(pts):
            ends = np.vstack([pts, trace.position[None, :]]) if np.all(np.isfinite(trace.position)) else pts.copy()
            if style.map_z_m is not None:
                ends[:, 2] = style.map_z_m
            else:
                ends[:, 2] -= style.trail_drop_m
            if style.map_z_m is not None:
                # A dark casing under the line on the maps, so that it reads over the bright plume.
                below = ends - np.array([0.0, 0.0, 0.05])
                for i in range(len(below) - 1):
                    out.connector(GEOM.mjGEOM_LINE, style.line_width_px + 3.0, below[i], below[i + 1], CASING_RGBA)
            grey = self._behaviour_rgba["find_plume"]
            for i in range(len(ends) - 1):
                rgba = self._behaviour_rgba.get(labels[min(i, len(labels) - 1)], grey)
                out.connector(GEOM.mjGEOM_LINE, style.line_width_px, ends[i], ends[i + 1], rgba, emission=1.0)
        det = trace.detections_xyz
        if len(det) and style.detection_radius_m > 0:
            det = det.copy()
            if style.map_z_m is not None:
                det[:, 2] = style.map_z_m + 0.1
            out.spheres(det, style.detection_radius_m, DETECTION_RGBA, emission=0.6)

    def _belief(self, out: GeomWriter, style: ViewStyle, xy, weight) -> None:
        xy, weight = np.asarray(xy, dtype=float).reshape(-1, 2), np.asarray(weight, dtype=float).reshape(-1)
        if len(xy) == 0 or not np.max(weight) > 0.0:
            return
        keep = np.argsort(-weight, kind="stable")[:MAX_BELIEF_POINTS]
        rgba = np.tile(np.float32(BELIEF_RGBA), (len(keep), 1))
        rgba[:, 3] = 0.25 + 0.75 * weight[keep] / np.max(weight)
        size = np.full((len(keep), 3), 0.6 * style.marker_radius_m)
        out.shapes(GEOM.mjGEOM_SPHERE, self._at(style, xy[keep]) - [0.0, 0.0, 0.1], size, rgba, emission=0.8)

    def _vehicle_arrow(self, out: GeomWriter, style: ViewStyle, trace: MissionTrace) -> None:
        p = trace.position.copy()
        if style.map_z_m is not None:
            p[2] = style.map_z_m + 0.5
        heading = trace.heading_rad
        tip = p + style.vehicle_arrow_m * np.array([math.cos(heading), math.sin(heading), 0.0])
        out.connector(GEOM.mjGEOM_ARROW, style.vehicle_arrow_m * 0.3, p, tip, VEHICLE_MARK_RGBA, emission=1.0)

    def _at(self, style: ViewStyle, xy) -> np.ndarray:
        """Points (n, 3) at ``xy`` (n, 2) on this view's marker layer."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        z = self.marker_z if style.map_z_m is None else style.map_z_m + 0.2
        return np.c_[xy, np.full(len(xy), z)]

    def _markers(self, out: GeomWriter, style: ViewStyle, planner_log, declared_xy) -> None:
        src = self.source_xyz
        if style.area_outline:
            corners = self._at(style, np.vstack([self.area_xy, self.area_xy[:1]]))
            for a, b in zip(corners[:-1], corners[1:]):
                out.connector(GEOM.mjGEOM_LINE, 1.5, a, b, AREA_RGBA, emission=1.0)
            ring = np.array([self.success_radius_m, self.success_radius_m, 0.05])
            out.shapes(GEOM.mjGEOM_CYLINDER, self._at(style, src[:2]), ring[None, :], np.float32([[1.0, 0.84, 0.0, 0.35]]))
        source_at = src[None, :] if style.map_z_m is None else self._at(style, src[:2])
        out.spheres(source_at, max(style.marker_radius_m, 0.5), TRUE_SOURCE_RGBA, emission=0.8)
        if style.beacons:
            out.connector(
                GEOM.mjGEOM_LINE,
                3.0,
                (src[0], src[1], self.seabed_z_m),
                (src[0], src[1], self.surface_z_m),
                TRUE_SOURCE_RGBA,
                emission=1.0,
            )
        if planner_log is not None:
            lt = [p["position_xy"] for p in planner_log.lt_points[-MAX_LT_POINTS:]]
            if lt:
                out.spheres(self._at(style, lt), 0.6 * style.marker_radius_m, LT_POINT_RGBA, emission=0.6)
            lcdp_s = [p["position_xy"] for p in planner_log.lcdp_s]
            if lcdp_s:
                out.spheres(self._at(style, lcdp_s), style.marker_radius_m, LCDP_S_RGBA, emission=0.6)
            line = centreline_of(planner_log)
            if line is not None:
                through, cl_dir = line
                mid = self._at(style, through)[0]
                d = CENTRELINE_HALF_LENGTH_M * np.array([math.cos(cl_dir), math.sin(cl_dir), 0.0])
                out.connector(GEOM.mjGEOM_LINE, style.line_width_px * 0.75, mid - d, mid + d, CENTRELINE_RGBA, emission=1.0)
        if declared_xy is not None:
            mid = self._at(style, declared_xy)[0]
            w = 2.0 * style.marker_radius_m
            for angle in (math.pi / 4, -math.pi / 4):
                d = w * np.array([math.cos(angle), math.sin(angle), 0.0])
                out.connector(GEOM.mjGEOM_CAPSULE, 0.25 * w, mid - d, mid + d, DECLARED_RGBA, emission=0.8)
            if style.beacons:
                out.connector(
                    GEOM.mjGEOM_LINE,
                    3.0,
                    (declared_xy[0], declared_xy[1], self.seabed_z_m),
                    (declared_xy[0], declared_xy[1], self.surface_z_m),
                    DECLARED_RGBA,
                    emission=1.0,
                )
