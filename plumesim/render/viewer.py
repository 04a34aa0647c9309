"""The interactive viewer's pieces: the mission drawn into a user scene, the keys, the display check.

``scripts/view.py`` flies a mission in MuJoCo's passive viewer (``mujoco.viewer.launch_passive``);
the model (hull, propeller, fins, seabed) is the viewer's own, and :class:`MissionScene` writes
the rest into the viewer's ``user_scn`` after every step: the plume particles, the trail
coloured by behaviour, the detections, the planner's markers (L_T, LCDP-S, centreline), the
true and the declared source. It reuses the videos' decoration (plumesim.render_scene through
``plumesim.render.scene_decorator``); the viewer's default style, ``'viewer'``, is the chase
view's (markers at the mission depth, beacons over the sources) with the whole plume's particle
subsample instead of the ones near the vehicle. Keys (:class:`ViewerKeys`): space pauses and
resumes, the right arrow (or N) steps once while paused, R restarts the mission (the same seed,
so the same plume).

Nothing here opens a window: the functions work on any ``mjvScene`` (the tests make one). Importing
this module does not import MuJoCo (the script picks its GL backend first).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from plumesim.render import RenderConfig

__all__ = ["MissionScene", "ViewerKeys", "display_available", "VIEWER_STYLES", "NO_DISPLAY_EXIT"]

NO_DISPLAY_EXIT = 3
"""The exit code of ``scripts/view.py`` where there is no display."""
VIEWER_STYLES = ("viewer", "chase", "topdown", "overview")

KEY_SPACE = 32
KEY_RIGHT = 262
KEY_N = ord("N")
KEY_R = ord("R")


def display_available(environ=None) -> bool:
    """True where a window can open: ``DISPLAY`` (X11) or ``WAYLAND_DISPLAY`` is set and not empty."""
    env = os.environ if environ is None else environ
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


class MissionScene:
    """What the viewer draws of a mission besides the model, written into a user scene.

    Args:
        env: a ``tasks`` environment.
        config: particle counts, sizes and colours (a :class:`RenderConfig`; its frame size is unused).
        style: one of :data:`VIEWER_STYLES` (the decoration styles of plumesim.render_scene, plus ``'viewer'``).
    """

    def __init__(self, env, config: RenderConfig | None = None, style: str = "viewer"):
        from plumesim.render.renderer import scene_decorator
        from plumesim.render.scene import MissionTrace

        if style not in VIEWER_STYLES:
            raise ValueError(f"style = {style!r}: must be one of {', '.join(map(repr, VIEWER_STYLES))}")
        self.config = config if config is not None else RenderConfig()
        self.decorator = scene_decorator(env, self.config)
        chase = self.decorator.styles["chase"]
        self.decorator.styles["viewer"] = dataclasses.replace(
            chase, local_particles=False, near_clear_m=0.0, particle_radius_m=self.config.particle_radius_topdown_m
        )
        self.style = style
        self.trace = MissionTrace(self.config)

    def restart(self) -> None:
        """Forget the trail and detections (a new mission)."""
        self.trace = type(self.trace)(self.config)

    def record(self, time_step, policy=None) -> None:
        """Add a control step's position, heading, behaviour and detection to the trail."""
        obs = time_step.observation
        behaviour = getattr(policy, "behaviour", None)
        self.trace.record(
            obs["position"], float(obs["heading"][0]), behaviour, bool(np.any(np.asarray(obs["chem_detected"]) > 0.5))
        )

    def fill(self, scene, env, policy=None) -> int:
        """Replace ``scene``'s geoms by the mission's decorations (particles, trail, markers); returns their count."""
        scene.ngeom = 0
        physics = env.physics
        self.decorator.prepare_particles(physics.plume, physics.vehicle_position(), [self.style])
        planner_log = getattr(getattr(policy, "planner", None), "log", None)
        declared = getattr(env.task, "declared_xy", None)
        self.decorator.decorate(scene, self.style, self.trace, planner_log, declared)
        return int(scene.ngeom)


class ViewerKeys:
    """The viewer's keys, as flags its loop reads (``key_callback`` of ``launch_passive``)."""

    def __init__(self, paused: bool = False):
        self.paused = bool(paused)
        self._steps = 0
        self._restart = False

    def __call__(self, keycode: int) -> None:
        if keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode in (KEY_RIGHT, KEY_N):
            self._steps += 1
        elif keycode == KEY_R:
            self._restart = True

    def take_restart(self) -> bool:
        """True once after R was pressed."""
        restart, self._restart = self._restart, False
        return restart

    def take_step(self) -> bool:
        """Whether the loop should fly one control step now: always while running, once per key press while paused."""
        if not self.paused:
            self._steps = 0
            return True
        if self._steps:
            self._steps -= 1
            return True
        return False
