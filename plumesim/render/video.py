"""Mission videos: an ``on_step`` observer of a mission that renders the frames as they fall due and encodes them.

    video = MissionVideo("mission.mp4", video_config=VideoConfig(speedup=10, fps=30))
    summary, recorder = run_mission(env, policy, task="straight", strategy="dual", seed=0, on_step=video)
    result = video.close()          # frames, wall time, file size, GL_RENDERER

Frame k shows the simulated time ``start_s + k * speedup / fps`` (VideoConfig): after each
control step, every frame due by the step's time is rendered (once per step: several frames
due within one 0.1 s step repeat it). The video ends on the mission's last state (with the
declaration) when the episode ends inside the window, else on the last frame of the window
(``duration_s``); that frame is held for ``hold_end_s``. Between frames the observer only
records the vehicle's trail (plumesim.render.scene.MissionTrace). H.264 goes through
imageio-ffmpeg's ffmpeg into a temporary file that is renamed at :meth:`MissionVideo.close`
(plumesim.atomic); ``frames_dir`` writes the rendered frames as PNG stills, each atomically.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time
from pathlib import Path

import numpy as np

from plumesim.atomic import atomic_path
from plumesim.render.config import RenderConfig, VideoConfig

__all__ = ["MissionVideo", "NoFrameError", "VideoResult", "h264_writer", "scheduled_frame_count"]

_EPS_S = 1e-6
"""Tolerance on the simulated clock (observations are rounded to 1 us)."""


def scheduled_frame_count(config: VideoConfig, end_s: float) -> int:
    """How many scheduled frames a mission gets, the end hold not included.

    Args:
        config: the video's schedule.
        end_s: the mission's last simulated time (s).

    Returns:
        The number of frames due from ``start_s`` to the end of the mission or of the window.
    """
    stop = end_s if config.duration_s is None else min(end_s, config.start_s + config.duration_s)
    if stop < config.start_s - _EPS_S:
        return 0
    return int(math.floor((stop - config.start_s) / config.frame_interval_s + 1e-9)) + 1


@dataclasses.dataclass(frozen=True)
class VideoResult:
    """What making a video took and gave."""

    path: Path | None
    """The video file, or None when only frames were written (``frames_dir``)."""
    frames: int
    """Frames in the video, the end hold included."""
    rendered: int
    """Frames actually rendered (a frame due twice in one step, or held, is rendered once)."""
    stills: int
    """PNG stills written to ``frames_dir``."""
    width_px: int
    """The frame's width (pixels)."""
    height_px: int
    """The frame's height (pixels)."""
    fps: float
    """Frames per second of the video."""
    sim_start_s: float
    """The mission time of the first frame (s)."""
    sim_end_s: float
    """The mission time of the last frame (s)."""
    wall_time_s: float
    """From the first frame to the closed file (the mission's steps in between included)."""
    render_time_s: float
    """Spent rendering (scene, particles, HUD), without the mission or the encoder's wait."""
    size_bytes: int
    """The video file's size (bytes)."""
    gl_renderer: str
    """The OpenGL renderer that drew the frames (GL_RENDERER)."""

    @property
    def render_fps(self) -> float:
        """Rendered frames per second of rendering time."""
        return self.rendered / self.render_time_s if self.render_time_s > 0 else float("nan")

    def describe(self) -> str:
        """What was made, in one line.

        Returns:
            The line.
        """
        where = f"{self.path} ({self.size_bytes / 1e6:.1f} MB)" if self.path is not None else "no video file"
        return (
            f"{self.frames} frames in {self.wall_time_s:.1f} s of wall time: {where}, {self.width_px}x{self.height_px} "
            f"at {self.fps:g} fps ({self.frames / self.fps:.1f} s of video, simulated {self.sim_start_s:.1f}-"
            f"{self.sim_end_s:.1f} s); {self.rendered} frames rendered in {self.render_time_s:.1f} s "
            f"({self.render_fps:.1f} frames/s); GL_RENDERER {self.gl_renderer!r}"
        )


class MissionVideo:
    """Renders a mission's frames as they fall due and writes the video (see the module docstring).

    Args:
        path: the .mp4 to write; None writes no video (e.g. only ``frames_dir``).
        render_config: what a frame shows (size, view, particles, HUD).
        video_config: when frames are taken, frame rate, encoder settings.
        frames_dir: if given, every rendered frame is also written there as a PNG.
        progress: a tqdm progress bar on stderr.
        title: shown in the HUD (e.g. 'straight / dual / seed 0').
        sim_end_hint_s: the latest the mission can end (its time limit), for the progress bar's total.

    Raises:
        ValueError: a path that does not end in ``.mp4``, or neither a path nor ``frames_dir``.
    """

    def __init__(
        self,
        path=None,
        *,
        render_config: RenderConfig | None = None,
        video_config: VideoConfig | None = None,
        frames_dir=None,
        progress: bool = False,
        title: str = "",
        sim_end_hint_s: float | None = None,
    ):
        self.path = None if path is None else Path(path)
        if self.path is not None and self.path.suffix.lower() != ".mp4":
            raise ValueError(f"path = {str(path)!r}: must end in .mp4 (H.264 in an MP4 container)")
        if self.path is None and frames_dir is None:
            raise ValueError("path = None and frames_dir = None: nothing to write")
        self.render_config = render_config if render_config is not None else RenderConfig()
        self.video_config = video_config if video_config is not None else VideoConfig()
        self.frames_dir = None if frames_dir is None else Path(frames_dir)
        self.title = title
        self._progress = progress
        self._sim_end_hint_s = sim_end_hint_s
        self._stack = contextlib.ExitStack()
        self._renderer = None
        self._trace = None
        self._writer = None
        self._bar = None
        self._k = 0  # next scheduled frame
        self._frames = 0
        self._stills = 0
        self._render_s = 0.0
        self._wall_start: float | None = None
        self._sim_first: float | None = None
        self._sim_last = 0.0
        self._trace_time_s = 0.0
        self._done = False
        self._last_frame: np.ndarray | None = None
        self._result: VideoResult | None = None

    # ----------------------------------------------------------------- the observer
    def __call__(self, env, time_step, policy) -> None:
        """Record the step, and render every frame that falls due by its time (``run_mission``'s ``on_step``).

        The first call opens the renderer and the encoder.

        Args:
            env: the mission's environment.
            time_step: its last dm_env time step.
            policy: the policy flying it (``last_output`` and its planner's log are drawn).

        Raises:
            plumesim.render.backend.RenderBackendError: the OpenGL backend cannot start.
        """
        if self._done:
            return
        if self._renderer is None:
            self._open(env)
        physics = env.physics
        obs = time_step.observation
        out = policy.last_output
        self._trace.record(
            physics.vehicle_position(),
            physics.heading(),
            None if out is None else out.behaviour,
            bool(np.any(np.asarray(obs["chem_detected"]) > 0.5)),
        )
        t = self._trace_time_s = float(obs["time"][0])
        cfg = self.video_config
        stop = math.inf if cfg.duration_s is None else cfg.start_s + cfg.duration_s
        frame = None
        while True:
            due = cfg.start_s + self._k * cfg.frame_interval_s
            if due > t + _EPS_S or due > stop + _EPS_S:
                break
            if frame is None:
                frame = self._render(env, time_step, policy, t)
            self._emit(frame)
            self._k += 1
        ended = time_step.last()
        if ended or t >= stop - _EPS_S:
            # The video ends: on the mission's last state (the declaration) if it ended in the
            # window, else on the last scheduled frame; either is held for hold_end_s.
            if ended and frame is None and cfg.start_s - _EPS_S <= t <= stop + _EPS_S:
                frame = self._render(env, time_step, policy, t)
                self._emit(frame)  # the last state, off the schedule: once, then held
            held = frame if frame is not None else self._last_frame
            if held is not None:
                for _ in range(int(round(cfg.hold_end_s * cfg.fps))):
                    self._emit(held)
            self._done = True
        if frame is not None:
            self._last_frame = frame

    def _open(self, env) -> None:
        from plumesim.render.renderer import MissionRenderer  # MuJoCo's GL starts only when a video is made
        from plumesim.render.scene import MissionTrace

        self._wall_start = time.perf_counter()
        self._renderer = MissionRenderer(env, self.render_config)
        self._trace = MissionTrace(self.render_config)
        if self.path is not None:
            tmp = self._stack.enter_context(atomic_path(self.path))
            self._writer = h264_writer(tmp, self.render_config, self.video_config)
        if self.frames_dir is not None:
            self.frames_dir.mkdir(parents=True, exist_ok=True)
        if self._progress:
            from tqdm import tqdm

            total = None
            if self._sim_end_hint_s is not None:
                total = scheduled_frame_count(self.video_config, self._sim_end_hint_s)
                total += int(round(self.video_config.hold_end_s * self.video_config.fps))
            self._bar = tqdm(total=total, unit="frame", desc="rendering", dynamic_ncols=True)

    def _render(self, env, time_step, policy, t: float) -> np.ndarray:
        from plumesim.render.renderer import hud_state

        start = time.perf_counter()
        hud = hud_state(env, time_step, policy, speedup=self.video_config.speedup, title=self.title)
        frame = self._renderer.render(env, policy, self._trace, hud=hud)
        self._render_s += time.perf_counter() - start
        if self._sim_first is None:
            self._sim_first = t
        self._sim_last = t
        if self.frames_dir is not None:
            self._write_still(frame, t)
        return frame

    def _write_still(self, frame: np.ndarray, t: float) -> None:
        from PIL import Image

        path = self.frames_dir / f"frame_{self._frames:05d}_t{t:07.1f}s.png"
        with atomic_path(path) as tmp:
            Image.fromarray(frame).save(tmp, format="PNG")
        self._stills += 1

    def _emit(self, frame: np.ndarray) -> None:
        if self._writer is not None:
            self._writer.send(np.ascontiguousarray(frame))
        self._frames += 1
        if self._bar is not None:
            self._bar.update(1)

    # --------------------------------------------------------------------- closing
    def close(self) -> VideoResult:
        """Finish the file, renaming it into place, and say what was made; a second call returns the same.

        Returns:
            What was made: frames, times, the file's size and the GL renderer.

        Raises:
            RuntimeError: the video never saw a step.
            NoFrameError: the mission ended before ``start_s``; nothing is left behind.
        """
        if self._result is not None:
            return self._result
        if self._renderer is None:
            raise RuntimeError("MissionVideo.close(): it never saw a step (was it passed as on_step?)")
        if self._frames == 0:
            end = self._trace_time_s
            self.abort()
            raise NoFrameError(
                f"no frame fell due: the mission ended at {end:.1f} s, before start_s = {self.video_config.start_s:g} s"
            )
        gl = self._renderer.gl_info.renderer
        try:
            if self._writer is not None:
                self._writer.close()  # ffmpeg flushes and exits
            self._stack.close()  # renames the temporary file into place
        finally:
            self._renderer.close()
            if self._bar is not None:
                self._bar.close()
        size = self.path.stat().st_size if self.path is not None else 0
        cfg = self.render_config
        self._result = VideoResult(
            path=self.path,
            frames=self._frames,
            rendered=self._renderer.frames_rendered,
            stills=self._stills,
            width_px=cfg.width_px,
            height_px=cfg.height_px,
            fps=self.video_config.fps,
            sim_start_s=self._sim_first if self._sim_first is not None else float("nan"),
            sim_end_s=self._sim_last,
            wall_time_s=time.perf_counter() - self._wall_start,
            render_time_s=self._render_s,
            size_bytes=size,
            gl_renderer=gl,
        )
        return self._result

    def abort(self) -> None:
        """Stop without a video: the temporary file is removed (after an error in the mission)."""
        if self._renderer is None or self._result is not None:
            return
        try:
            if self._writer is not None:
                self._writer.close()
        finally:
            with contextlib.suppress(_Aborted):
                self._stack.__exit__(_Aborted, _Aborted(), None)
            self._renderer.close()
            if self._bar is not None:
                self._bar.close()
        self._result = None
        self._renderer = None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()
        return False


def h264_writer(path, render_config: RenderConfig, video_config: VideoConfig):
    """Start an H.264 encoder of RGB frames (yuv420p, the moov atom first).

    Args:
        path: the file to write.
        render_config: the frames' size.
        video_config: the fps, crf and preset.

    Returns:
        A started imageio-ffmpeg generator: ``send(frame)``, then ``close()``.
    """
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        os.fspath(path),
        (render_config.width_px, render_config.height_px),
        fps=video_config.fps,
        codec="libx264",
        pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p",
        quality=None,
        macro_block_size=2,
        ffmpeg_log_level="error",
        output_params=["-crf", str(video_config.crf), "-preset", video_config.preset, "-movflags", "+faststart"],
    )
    writer.send(None)
    return writer


class NoFrameError(ValueError):
    """The mission ended before the video's ``start_s``: there is nothing to write."""


class _Aborted(Exception):
    """Thrown into the temporary file's context so that it removes the file."""
