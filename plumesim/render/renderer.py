"""Off-screen rendering of plume-tracing missions: views, scene decoration and the HUD, one frame at a time.

:class:`MissionRenderer` draws frames of an environment of the ``tasks`` domain (any dm_control
environment whose physics has the ``tasks.plume_tracing.Physics`` accessors) through MuJoCo's
off-screen context (``MUJOCO_GL=egl``; plumesim.render.backend starts it and explains a failure).
A frame is one of the MJCF's cameras, ``chase``, ``topdown`` (both follow the vehicle) or
``overview`` (fixed, the whole area), or the default composite: the overview on the left, chase
above top-down on the right. Into each view's scene it adds the plume particles, the trail and
the markers (plumesim.render.scene, written through plumesim.render.geoms) and over the frame the HUD
(plumesim.render.hud).

Rendering is off the mission path: a video is an ``on_step`` observer of
``plumesim.mission.missions.run_mission`` (plumesim.render.video.MissionVideo), and nothing here runs unless
one is asked for. The renderer draws from a copy of the simulation's model, whose off-screen
buffer, sphere tessellation, anti-aliasing and fog it may change without touching the physics.

    renderer = MissionRenderer(env, RenderConfig(width_px=640, height_px=480, view="chase"))
    trace = MissionTrace(renderer.config)
    ... trace.record(...) after each step ...
    frame = renderer.render(env, policy, trace)        # (480, 640, 3) uint8
"""

from __future__ import annotations

import copy
import dataclasses
import math

import mujoco
import numpy as np

from plumesim.planner.types import PlannerLog
from plumesim.render.backend import GLInfo, gl_strings, open_renderer, probe_backend
from plumesim.render.config import RenderConfig
from plumesim.render.hud import HudState, Panel, draw_hud
from plumesim.render.interfaces import RenderedPolicy, RenderedTask
from plumesim.render.scene import MAX_BELIEF_POINTS, MAX_LT_POINTS, MissionTrace, SceneDecorator, centreline_of, planner_belief

__all__ = ["MissionRenderer", "layout", "hud_state", "MissionTrace", "scene_decorator"]

_FLAG = mujoco.mjtRndFlag
FOG_START_M = 30.0
FOG_END_M = 150.0
FOG_RGBA = (0.03, 0.17, 0.26, 1.0)
"""Deep blue-green water, the lower colour of the scene's skybox gradient (assets/remus100/scene.xml)."""
MAX_MODEL_GEOMS = 200
"""Room for the model's own geoms (the REMUS and the seabed: 21) and MuJoCo's decor."""
MAX_OTHER_MARKERS = 300
"""Room for the markers without a cap of their own: LCDP-S (N_D of them before a declaration), the
sources, the declaration, the centreline, the area's outline, the vehicle's arrow."""


MAP_CAMERAS = ("overview", "topdown")
"""The cameras looking straight down, which the videos draw as orthographic maps."""


def _make_orthographic(model, name: str, depth_m: float) -> None:
    """Make the downward camera ``name`` orthographic, showing what its perspective showed at the mission depth.

    An orthographic view from above is a true map: the trail and markers, drawn on a layer
    above the plume (plumesim.render.scene.MAP_Z_M), lie exactly over the water they describe,
    wherever they are in the view. Its height (MuJoCo's orthographic ``fovy``, in metres) is
    the perspective view's at the vehicle's depth: 2 d tan(fovy / 2) for a camera d above it
    (the overview, 640 m up, shows 538 m; the top-down view, 70 m up, 58 m). The MJCF keeps its
    perspective cameras (MuJoCo 4.0's compiler refuses an orthographic fovy of 180 or more).
    """
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cam < 0 or model.cam_projection[cam] == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC:
        return
    # A world camera's height is absolute; a body camera's is its offset over the body, at the mission depth.
    height = model.cam_pos[cam][2] + (depth_m if model.cam_bodyid[cam] == 0 else 0.0)
    model.cam_fovy[cam] = 2.0 * height * math.tan(math.radians(model.cam_fovy[cam]) / 2.0)
    model.cam_projection[cam] = mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC


PAPER_AREA_SIZE_M = 500.0
"""The side of the paper's area, which the MJCF's overview camera frames (section IV)."""


def _frame_overview(model, corners) -> None:
    """Centre the orthographic overview on the area's bounding box and scale its view to the box's larger side."""
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "overview")
    if cam < 0:
        return
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    model.cam_pos[cam][:2] = 0.5 * (lo + hi)
    model.cam_fovy[cam] *= float(max(hi - lo)) / PAPER_AREA_SIZE_M


def layout(config: RenderConfig) -> list[Panel]:
    """The panels of a frame: one view filling it, or the composite.

    The composite is the overview, square, on the left, and chase above top-down on the right.

    Args:
        config: the frame's size and view.

    Returns:
        The panels, each a view and its place in the frame (px).
    """
    w, h = config.width_px, config.height_px
    if config.view != "composite":
        return [Panel(config.view, 0, 0, w, h)]
    top = h // 2
    return [Panel("overview", 0, 0, h, h), Panel("chase", h, 0, w - h, top), Panel("topdown", h, top, w - h, h - top)]


def _planner_log(policy: RenderedPolicy | None) -> PlannerLog:
    """The policy's planner log; an empty one for an agent without a planner (``policy=None``: nothing to mark)."""
    return _NO_PLANNER_LOG if policy is None else policy.planner.log


_NO_PLANNER_LOG = PlannerLog()


def hud_state(env, time_step, policy: RenderedPolicy | None, *, speedup: float, title: str = "") -> HudState:
    """The HUD's values for the environment's current state.

    The true source's distance is among them: the HUD is for people, not for the planner.

    Args:
        env: a ``tasks`` environment; ``env.task`` is a :class:`~plumesim.render.interfaces.RenderedTask`.
        time_step: its last dm_env time step.
        policy: the policy flying it; None for an agent without a planner (the Gymnasium
            adapter's): no behaviour, no centreline.
        speedup: simulated over video time, shown.
        title: a line of text shown above the values.

    Returns:
        The HUD's state: time, behaviour, readings, detections, CL_dir, the distance to the source
        and the declaration with its error.
    """
    task: RenderedTask = env.task
    obs = time_step.observation
    out = None if policy is None else policy.last_output
    sensor = task.scenario.chem_sensor
    source_xy = task.source_xy
    position = np.asarray(obs["position"], dtype=float)
    declared = task.declared_xy
    if declared is None and out is not None and out.declared:
        declared = out.source_estimate_xy
    error = None if declared is None else math.dist(declared, source_xy)
    radius = task.success_radius_m
    line = centreline_of(_planner_log(policy))
    return HudState(
        time_s=float(obs["time"][0]),
        speedup=float(speedup),
        behaviour=None if out is None else out.behaviour,
        sub_behaviour=None if out is None else out.sub_behaviour,
        c_left=float(obs["chem_left"][0]),
        c_right=float(obs["chem_right"][0]),
        detect_left=bool(obs["chem_detected"][0] > 0.5),
        detect_right=bool(obs["chem_detected"][1] > 0.5),
        threshold_gpm3=float(sensor.threshold_gpm3),
        cl_dir_deg=None if line is None else math.degrees(line[1]),
        distance_to_source_m=math.dist(position[:2], source_xy),
        title=title,
        declared_xy=None if declared is None else (float(declared[0]), float(declared[1])),
        declared_error_m=error,
        declared_success=None if error is None else error <= radius,
    )


def scene_decorator(env, config: RenderConfig) -> SceneDecorator:
    """The scene decoration of an environment's mission, for the frames and the interactive viewer.

    Args:
        env: a ``tasks`` environment.
        config: what to draw.

    Returns:
        A :class:`SceneDecorator` with the mission's true source, success radius, sensing radius,
        depth and area.
    """
    task: RenderedTask = env.task
    scenario = task.scenario
    # The true source the task scores against (a user's plume field replaces the particles, not the source).
    return SceneDecorator(
        config,
        source_xyz=(*task.source_xy, float(scenario.plume.source[2])),
        success_radius_m=task.success_radius_m,
        sensing_radius_m=scenario.chem_sensor.sensing_radius_m,
        depth_m=float(scenario.depth_m),
        area_xy=scenario.area.vertices,
    )


class MissionRenderer:
    """Frames of a plume-tracing environment (see the module docstring).

    A context manager: leaving the block closes its OpenGL contexts.

    Args:
        env: a ``tasks`` environment (reset or not: the renderer reads its physics at each frame).
        config: what to draw and at what size; None for the default.

    Raises:
        plumesim.render.backend.RenderBackendError: the OpenGL backend of ``MUJOCO_GL`` cannot
            start, saying why and what to try.
    """

    def __init__(self, env, config: RenderConfig | None = None):
        self.config = cfg = config if config is not None else RenderConfig()
        self.gl_info: GLInfo = probe_backend()
        physics = env.physics
        self.panels = layout(cfg)
        self.decorator = scene_decorator(env, cfg)
        depth = -self.decorator.marker_z
        self._model = self._render_model(physics.model.ptr, cfg, self.gl_info, depth, self.decorator.area_xy)
        # Room for every decoration at its cap: particles, the trail and its casing, detections, L_T points, the rest.
        n_particles = max(cfg.max_particles_overview, cfg.max_particles_local)
        n_decor = (
            n_particles
            + 2 * (cfg.trail_max_points + 1)
            + cfg.max_detections
            + MAX_LT_POINTS
            + MAX_BELIEF_POINTS
            + MAX_OTHER_MARKERS
        )
        self._max_geom = MAX_MODEL_GEOMS + n_decor
        self._renderers = {}
        for p in self.panels:
            self._renderers[p.view] = open_renderer(self._model, p.width, p.height, max_geom=self._max_geom)
        # Ask the context that draws the frames (the last one made is current) which OpenGL it is.
        vendor, renderer, version = gl_strings()
        self.gl_info = dataclasses.replace(self.gl_info, vendor=vendor, renderer=renderer, version=version)
        self._option = mujoco.MjvOption()
        self._buffers = {p.view: np.empty((p.height, p.width, 3), dtype=np.uint8) for p in self.panels}
        self.frames_rendered = 0

    @staticmethod
    def _render_model(model, cfg: RenderConfig, gl: GLInfo, depth_m: float, area_corners=None):
        """A copy of ``model`` with the renderer's visual settings (the simulation's model is left as it is),
        its overview over ``area_corners`` (the MJCF frames the paper's area)."""
        m = copy.copy(model)
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), cfg.width_px)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), cfg.height_px)
        m.vis.quality.offsamples = cfg.msaa_samples if cfg.msaa_samples is not None else (0 if gl.software else 4)
        m.vis.quality.numslices = cfg.sphere_slices
        m.vis.quality.numstacks = max(4, cfg.sphere_slices // 2)
        for name in MAP_CAMERAS:
            _make_orthographic(m, name, depth_m)
        if area_corners is not None:
            _frame_overview(m, np.asarray(area_corners, dtype=float))
        extent = float(m.stat.extent)
        m.vis.map.fogstart = FOG_START_M / extent
        m.vis.map.fogend = FOG_END_M / extent
        m.vis.rgba.fog[:] = FOG_RGBA
        return m

    def render(self, env, policy: RenderedPolicy | None, trace: MissionTrace, *, hud: HudState | None = None) -> np.ndarray:
        """Draw one frame of the environment's current state.

        Args:
            env: the environment the renderer was made for.
            policy: the policy flying it (its planner's markers are drawn); None for an agent
                without a planner.
            trace: the mission's trail and detections so far.
            hud: the HUD's values (:func:`hud_state`), overlaid; None for no HUD.

        Returns:
            The frame, a ``(height, width, 3)`` uint8 array.
        """
        physics = env.physics
        cfg = self.config
        self.decorator.prepare_particles(physics.plume, physics.vehicle_position(), [p.view for p in self.panels])
        planner_log = _planner_log(policy)
        declared = env.task.declared_xy
        belief = planner_belief(policy)
        frame = np.empty((cfg.height_px, cfg.width_px, 3), dtype=np.uint8)
        data = physics.data.ptr
        for p in self.panels:
            r = self._renderers[p.view]
            r.update_scene(data, camera=p.view, scene_option=self._option)
            flags = r.scene.flags
            flags[_FLAG.mjRND_SHADOW] = 0  # no light casts one; the pass would still cost a software renderer
            flags[_FLAG.mjRND_REFLECTION] = 0
            flags[_FLAG.mjRND_FOG] = int(cfg.fog and p.view == "chase")
            self.decorator.decorate(r.scene, p.view, trace, planner_log, declared, belief)
            buf = self._buffers[p.view]
            r.render(out=buf)
            frame[p.y : p.y + p.height, p.x : p.x + p.width] = buf
        if hud is not None and cfg.hud:
            draw_hud(frame, self.panels, hud, cfg.colour_range_gpm3, cfg.particle_colour_by, cfg.age_range_s)
        self.frames_rendered += 1
        return frame

    def close(self) -> None:
        """Free the OpenGL contexts; the renderer draws no more frames."""
        for r in self._renderers.values():
            r.close()
        self._renderers = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
