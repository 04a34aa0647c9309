"""The interactive viewer's pieces: the mission drawn into a user scene, the cameras, the keys, the pace.

``plumesim view`` (plumesim.commands.view) flies a mission in MuJoCo's passive viewer
(``mujoco.viewer.launch_passive``). The model is the viewer's own, and :class:`MissionScene`
writes the rest into the viewer's ``user_scn``: the plume particles, the trail coloured by
behaviour, the detections, the planner's markers, the true and the declared source. It reuses
the videos' decoration (``plumesim.render.renderer.scene_decorator``), one style per camera
(:data:`CAMERA_STYLES`).

- Cameras (:data:`CAMERAS`, :func:`aim_camera`): MuJoCo's tracking camera first; C cycles to the
  MJCF's ``chase``, ``topdown`` and ``overview`` cameras and the free camera.
- Keys (:class:`ViewerKeys`): space pauses and resumes, the right arrow (or N) steps once while
  paused, R restarts the mission (the same seed), C the camera.
- Pace (:class:`ViewerPace`): simulated time follows the wall clock at ``speed``; a frame is drawn
  only when one is due, so that drawing takes at most ``draw_share`` of the wall time.

docs/guide/rendering.md, "The interactive viewer", describes it in full. Nothing here opens a
window: the functions work on any ``mjvScene`` and ``mjvCamera`` (the tests make them).
Importing this module does not import MuJoCo (the command picks its GL backend first).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time

import numpy as np

from plumesim.render import RenderConfig

__all__ = [
    "MissionScene",
    "ViewerKeys",
    "ViewerPace",
    "HeadingFollower",
    "aim_camera",
    "display_available",
    "CAMERAS",
    "CAMERA_STYLES",
    "VIEWER_STYLES",
    "NO_DISPLAY_EXIT",
]

NO_DISPLAY_EXIT = 3
"""The exit code of ``plumesim view`` where there is no display."""
CAMERAS = ("tracking", "chase", "topdown", "overview", "free")
"""The viewer's cameras, in the order C cycles them."""
CAMERA_STYLES = {"tracking": "tracking", "chase": "chase", "topdown": "topdown", "overview": "overview", "free": "viewer"}
"""The decoration style each camera draws with (sizes that read at its distance)."""
VIEWER_STYLES = ("tracking", "viewer", "chase", "topdown", "overview")

TRACKING_DISTANCE_M = 30.0
"""The tracking camera's distance from the vehicle: the hull and the 20-30 m of water a plume crossing spans around it."""
TRACKING_ELEVATION_DEG = -50.0
"""Looking down on the vehicle, so that the plume's particles at its depth fill the view around it
(a lower camera sees past the vehicle to the seabed, and misses a plume beside or behind it)."""
TRACKING_PARTICLE_RADIUS_M = 0.09
"""Particle radius of the tracking view (m): a few pixels at its distance, under the hull's 0.19 m."""
FREE_DISTANCE_M = 80.0

KEY_SPACE = 32
KEY_RIGHT = 262
KEY_N = ord("N")
KEY_R = ord("R")
KEY_C = ord("C")


def display_available(environ=None) -> bool:
    """Whether a window can open: ``DISPLAY`` (X11) or ``WAYLAND_DISPLAY`` is set and not empty.

    Args:
        environ: the environment to read; None for ``os.environ``.

    Returns:
        True where a window can open.
    """
    env = os.environ if environ is None else environ
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


class MissionScene:
    """What the viewer draws of a mission besides the model, written into a user scene.

    Args:
        env: a ``tasks`` environment.
        config: particle counts, sizes and colours (a :class:`RenderConfig`; its frame size is unused).
        style: one of :data:`VIEWER_STYLES`: the decoration styles of plumesim.render.scene, plus
            ``'tracking'`` (the chase style's markers, the particles near the vehicle at a size that
            reads from the tracking camera) and ``'viewer'`` (the whole plume's particle subsample,
            for the free camera). :attr:`style` may be changed between fills.

    Raises:
        ValueError: an unknown style.
    """

    def __init__(self, env, config: RenderConfig | None = None, style: str = "viewer"):
        from plumesim.render.renderer import scene_decorator
        from plumesim.render.scene import MissionTrace

        if style not in VIEWER_STYLES:
            raise ValueError(f"style = {style!r}: must be one of {', '.join(map(repr, VIEWER_STYLES))}")
        self.config = config if config is not None else RenderConfig()
        """Particle counts, sizes and colours."""
        self.decorator = scene_decorator(env, self.config)
        """The scene decorator that writes the markers and particles, with its ``viewer`` and ``tracking`` styles."""
        chase = self.decorator.styles["chase"]
        self.decorator.styles["viewer"] = dataclasses.replace(
            chase, local_particles=False, near_clear_m=0.0, particle_radius_m=self.config.particle_radius_topdown_m
        )
        self.decorator.styles["tracking"] = dataclasses.replace(
            chase, near_clear_m=0.0, particle_radius_m=TRACKING_PARTICLE_RADIUS_M
        )
        self.style = style
        """The decoration style of the next fill, one of ``VIEWER_STYLES``."""
        self.trace = MissionTrace(self.config)
        """The mission's trail and detections so far."""

    def restart(self) -> None:
        """Forget the trail and detections (a new mission)."""
        self.trace = type(self.trace)(self.config)

    def record(self, time_step, policy=None) -> None:
        """Add a control step's position, heading, behaviour and detection to the trail.

        Args:
            time_step: the step's dm_env time step.
            policy: the policy flying (its ``behaviour``); None for none.
        """
        obs = time_step.observation
        behaviour = getattr(policy, "behaviour", None)
        self.trace.record(
            obs["position"], float(obs["heading"][0]), behaviour, bool(np.any(np.asarray(obs["chem_detected"]) > 0.5))
        )

    def fill(self, scene, env, policy=None) -> int:
        """Replace a scene's geoms by the mission's decorations: particles, trail, markers.

        Args:
            scene: the viewer's ``user_scn``.
            env: the mission's environment.
            policy: the policy flying (its planner's markers are drawn); None for none.

        Returns:
            The number of geoms written.
        """
        scene.ngeom = 0
        physics = env.physics
        self.decorator.prepare_particles(physics.plume, physics.vehicle_position(), [self.style])
        planner_log = getattr(getattr(policy, "planner", None), "log", None)
        declared = getattr(env.task, "declared_xy", None)
        self.decorator.decorate(scene, self.style, self.trace, planner_log, declared)
        return int(scene.ngeom)


def aim_camera(camera, model, name: str, position_xyz, heading_rad: float) -> None:
    """Point the viewer's camera as one of :data:`CAMERAS`.

    Args:
        camera: the viewer's ``mjvCamera``.
        model: the ``MjModel``.
        name: ``'tracking'`` (MuJoCo's tracking camera on the vehicle's body, ``remus100``, from
            behind along ``heading_rad`` and above); ``'chase'``, ``'topdown'``, ``'overview'``
            (the MJCF's fixed cameras of those names); ``'free'`` (the free camera, over the
            vehicle).
        position_xyz: the vehicle's position (m).
        heading_rad: its heading (rad).

    Raises:
        ValueError: an unknown camera, or a model without the body or camera it names.
    """
    import mujoco

    kind = mujoco.mjtCamera
    if name not in CAMERAS:
        raise ValueError(f"camera = {name!r}: must be one of {', '.join(map(repr, CAMERAS))}")
    if name == "tracking":
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "remus100")
        if body < 0:
            raise ValueError("the model has no body 'remus100' for the tracking camera to follow")
        camera.type = kind.mjCAMERA_TRACKING
        camera.trackbodyid = body
        camera.fixedcamid = -1
        camera.distance = TRACKING_DISTANCE_M
        camera.elevation = TRACKING_ELEVATION_DEG
        camera.azimuth = math.degrees(heading_rad)  # MuJoCo's azimuth is where the camera looks
        camera.lookat[:] = position_xyz
    elif name == "free":
        camera.type = kind.mjCAMERA_FREE
        camera.trackbodyid = -1
        camera.fixedcamid = -1
        camera.lookat[:] = position_xyz
        camera.distance = FREE_DISTANCE_M
        camera.elevation = -45.0
        camera.azimuth = math.degrees(heading_rad)
    else:
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
        if cam < 0:
            raise ValueError(f"the model has no camera {name!r}")
        camera.type = kind.mjCAMERA_FIXED
        camera.fixedcamid = cam


class HeadingFollower:
    """Turns the tracking camera with the vehicle: its azimuth follows the heading, smoothed.

    MuJoCo's tracking camera follows a body's position but keeps its direction, so a vehicle
    that turns upstream would leave the plume behind the camera. Each :meth:`update` turns the
    camera by the change of a smoothed heading (a first-order lag of ``time_constant_s``
    simulated seconds: a zigzag's turns swing it gently), so an azimuth the user set with the
    mouse is kept as an offset.

    Args:
        heading_rad: the vehicle's heading at the start (rad).
        time_s: the simulated time at the start (s).
        time_constant_s: the smoothing's time constant (simulated s).
    """

    def __init__(self, heading_rad: float, time_s: float, time_constant_s: float = 4.0):
        self.heading_rad = float(heading_rad)
        self.time_s = float(time_s)
        self.time_constant_s = float(time_constant_s)

    def update(self, camera, heading_rad: float, time_s: float) -> None:
        """Turn the camera by the smoothed heading's change since the last update.

        Args:
            camera: the ``mjvCamera`` (its azimuth, degrees).
            heading_rad: the vehicle's heading now (rad).
            time_s: the simulated time now (s).
        """
        dt = max(float(time_s) - self.time_s, 0.0)
        error = math.remainder(float(heading_rad) - self.heading_rad, 2.0 * math.pi)
        turn = error * (1.0 - math.exp(-dt / self.time_constant_s))
        self.heading_rad += turn
        self.time_s = float(time_s)
        camera.azimuth = camera.azimuth + math.degrees(turn)


class ViewerKeys:
    """The viewer's keys, as flags its loop reads (``key_callback`` of ``launch_passive``).

    Args:
        paused: start paused.
        camera: the camera of :data:`CAMERAS` to start on; C moves to the next one.

    Raises:
        ValueError: an unknown camera.
    """

    def __init__(self, paused: bool = False, camera: str = "tracking"):
        if camera not in CAMERAS:
            raise ValueError(f"camera = {camera!r}: must be one of {', '.join(map(repr, CAMERAS))}")
        self.paused = bool(paused)
        """True while the viewer is paused (the space bar toggles it)."""
        self.camera = camera
        """The active camera, one of ``CAMERAS``."""
        self._steps = 0
        self._restart = False
        self._camera_changed = True  # the first camera is to be set

    def __call__(self, keycode: int) -> None:
        """Take a key press (the viewer's ``key_callback``).

        Args:
            keycode: the GLFW key code.
        """
        if keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode in (KEY_RIGHT, KEY_N):
            self._steps += 1
        elif keycode == KEY_R:
            self._restart = True
        elif keycode == KEY_C:
            self.camera = CAMERAS[(CAMERAS.index(self.camera) + 1) % len(CAMERAS)]
            self._camera_changed = True

    def take_restart(self) -> bool:
        """Whether R was pressed since the last call.

        Returns:
            True once after R was pressed.
        """
        restart, self._restart = self._restart, False
        return restart

    def take_camera(self) -> str | None:
        """The camera to switch to.

        Returns:
            The camera's name once after C was pressed (and once at the start); else None.
        """
        changed, self._camera_changed = self._camera_changed, False
        return self.camera if changed else None

    def take_step(self) -> bool:
        """Whether the loop should fly one control step now.

        Returns:
            Always True while running; while paused, True once per key press.
        """
        if not self.paused:
            self._steps = 0
            return True
        if self._steps:
            self._steps -= 1
            return True
        return False


class ViewerPace:
    """When the viewer's loop flies control steps and when it draws a frame.

    The mission's simulated time follows the wall clock: ``speed`` simulated seconds per wall
    second from the last :meth:`anchor` (the start, a resume, a restart). Frames are drawn when
    due: at most ``max_fps`` a second, and after a frame that took ``d`` seconds to draw not
    before ``d * (1 - draw_share) / draw_share`` seconds more, so that drawing takes at most
    ``draw_share`` of the wall time and the rest goes to the mission. A mission that cannot keep
    its pace even so (its steps alone are too slow) still gets a frame every ``1 / min_fps`` s.

    Args:
        speed: simulated seconds per wall second; 0: unpaced (as fast as the steps go).
        control_dt_s: the mission's control step (s).
        max_fps: most frames per wall second.
        draw_share: most fraction of the wall time spent drawing, in (0, 1].
        min_fps: least frames per wall second.
        clock: the wall clock (s), ``time.perf_counter`` by default.

    Raises:
        ValueError: a value out of range.
    """

    def __init__(
        self,
        speed: float,
        control_dt_s: float,
        *,
        max_fps: float = 30.0,
        draw_share: float = 0.5,
        min_fps: float = 2.0,
        clock=time.perf_counter,
    ):
        for name, value, ok in (
            ("speed", speed, speed >= 0),
            ("control_dt_s", control_dt_s, control_dt_s > 0),
            ("max_fps", max_fps, max_fps > 0),
            ("draw_share", draw_share, 0 < draw_share <= 1),
            ("min_fps", min_fps, 0 < min_fps <= max_fps),
        ):
            if not (math.isfinite(value) and ok):
                raise ValueError(f"{name} = {value!r}: out of range")
        self.speed = float(speed)
        """Simulated seconds per wall second; 0: unpaced."""
        self.control_dt_s = float(control_dt_s)
        """The mission's control step (s)."""
        self.max_fps = float(max_fps)
        """Most frames per wall second."""
        self.draw_share = float(draw_share)
        """Most fraction of the wall time spent drawing."""
        self.min_fps = float(min_fps)
        """Least frames per wall second."""
        self.clock = clock
        """The wall clock (s)."""
        self.frames = 0
        """Frames drawn so far."""
        self.draw_s = 0.0
        """Wall time spent drawing them (s)."""
        now = clock()
        self._next_draw = now
        self._latest_draw = now
        self.anchor(0.0)

    def anchor(self, sim_time_s: float) -> None:
        """Count the mission's pace from now.

        Args:
            sim_time_s: the mission's simulated time now (s).
        """
        self._wall0 = self.clock()
        self._sim0 = float(sim_time_s)

    def target_s(self) -> float:
        """Where the mission should be now.

        Returns:
            The simulated time (s); infinite when unpaced.
        """
        if self.speed == 0:
            return math.inf
        return self._sim0 + self.speed * (self.clock() - self._wall0)

    def should_step(self, sim_time_s: float) -> bool:
        """Whether to fly another control step now.

        Args:
            sim_time_s: the mission's simulated time (s).

        Returns:
            True while the mission is behind the clock and no frame is overdue (unpaced: until the
            next frame is due).
        """
        now = self.clock()
        if now >= self._latest_draw:
            return False
        if self.speed == 0:
            return now < self._next_draw
        return sim_time_s + 0.5 * self.control_dt_s <= self.target_s()

    def advance(self, step, sim_time_s, ended) -> bool:
        """Fly the control steps that are due: ``step()`` while :meth:`should_step` and not ``ended()``.

        Args:
            step: flies one control step.
            sim_time_s: returns the mission's simulated time (s).
            ended: returns True once the mission has ended.

        Returns:
            True when at least one step was flown.
        """
        flown = False
        while not ended() and self.should_step(sim_time_s()):
            step()
            flown = True
        return flown

    def draw_due(self) -> bool:
        """Whether a frame is due.

        Returns:
            True once the next frame's time has come.
        """
        return self.clock() >= self._next_draw

    def drew(self, started_s: float) -> None:
        """Note a frame drawn from ``started_s`` until now; the next is due after it, as the pace says.

        Args:
            started_s: the clock when drawing began (s).
        """
        now = self.clock()
        cost = max(now - started_s, 0.0)
        self.frames += 1
        self.draw_s += cost
        self._next_draw = max(started_s + 1.0 / self.max_fps, now + cost * (1.0 - self.draw_share) / self.draw_share)
        self._latest_draw = now + 1.0 / self.min_fps

    def wait_s(self, sim_time_s: float) -> float:
        """How long the loop may sleep before a step or a frame falls due.

        Args:
            sim_time_s: the mission's simulated time (s).

        Returns:
            The time (s), at most 50 ms.
        """
        now = self.clock()
        until = self._next_draw - now
        if self.speed > 0:
            until = min(until, (sim_time_s + 0.5 * self.control_dt_s - self.target_s()) / self.speed)
        return min(max(until, 0.0), 0.05)

    def achieved_speed(self, sim_time_s: float) -> float:
        """The pace the mission kept since the last :meth:`anchor`.

        Args:
            sim_time_s: the mission's simulated time now (s).

        Returns:
            Simulated seconds per wall second.
        """
        wall = self.clock() - self._wall0
        return (float(sim_time_s) - self._sim0) / wall if wall > 0 else 0.0
