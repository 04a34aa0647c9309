"""Benchmark of the mission videos: frames per second of each view, with and without the plume, and the encoder.

It needs an environment of the ``tasks`` domain, which plumesim does not import (docs/design.md),
so it is not one of ``SUITES``: ``scripts/render_benchmark.py`` builds the environment, flies
the mission into the plume and calls :func:`frame_rates`. Figures (medians over ``repeats``
frames, each after one more 0.1 s control step, so that particles and vehicle move as in a video):
- ``gl``: GL_VENDOR / GL_RENDERER / GL_VERSION of the context that drew them (llvmpipe is
  Mesa's software rasterizer on the CPU, not a GPU);
- ``views``: for each case (view and size, plume drawn or not) ``frame_ms`` and
  ``frames_per_s`` of :meth:`plumesim.render.renderer.MissionRenderer.render`, everything a video
  frame costs but the encoder (particle choice and colours, scene, OpenGL, read-back, HUD);
- ``encode``: milliseconds per frame that ``libx264`` takes at the default settings;
- ``trace_step_us``: what the video observer costs a control step on which no frame is due.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import tempfile
import time

import numpy as np

from plumesim.render.config import RenderConfig, VideoConfig

__all__ = ["frame_rates", "CASES"]

CASES = (
    ("chase", 640, 480),
    ("topdown", 640, 480),
    ("overview", 640, 480),
    ("composite", 640, 480),
    ("composite", 960, 540),
    ("composite", 1280, 720),
)
"""(view, width, height) of each measured case: every view at 640 x 480, and the composite at three sizes."""


def _median_ms(samples) -> float:
    return 1e3 * statistics.median(samples)


class _Flight:
    """Steps the environment with the policy, recording the trail as a video would."""

    def __init__(self, env, policy, trace):
        self.env, self.policy, self.trace = env, policy, trace
        self.time_step = env.reset()

    def step(self):
        self.time_step = self.env.step(self.policy(self.time_step))
        physics = self.env.physics
        detected = bool(np.any(self.time_step.observation["chem_detected"] > 0.5))
        self.trace.record(physics.vehicle_position(), physics.heading(), self.policy.last_output.behaviour, detected)
        return self.time_step

    @property
    def time_s(self) -> float:
        return float(self.time_step.observation["time"][0])


def frame_rates(env, policy, *, fly_to_s: float = 200.0, repeats: int = 15, cases=CASES, encode_frames: int = 60) -> dict:
    """Fly ``policy`` from reset to ``fly_to_s`` (default: inside the straight plume), then time the renderer.

    See the module docstring for the figures.
    """
    from plumesim.render.renderer import MissionRenderer, hud_state
    from plumesim.render.scene import MissionTrace

    figures: dict = {"views": {}}
    flight = _Flight(env, policy, MissionTrace())
    while flight.time_s < fly_to_s and not flight.time_step.last():
        flight.step()
    for view, width, height in cases:
        for draw in (True, False):
            cfg = RenderConfig(width_px=width, height_px=height, view=view, draw_plume=draw)
            with MissionRenderer(env, cfg) as renderer:
                figures.setdefault("gl", dataclasses.asdict(renderer.gl_info))
                samples = []
                for k in range(repeats + 1):
                    time_step = flight.step()
                    start = time.perf_counter()
                    renderer.render(env, policy, flight.trace, hud=hud_state(env, time_step, policy, speedup=10.0))
                    if k:  # the first frame warms the caches (textures, numba)
                        samples.append(time.perf_counter() - start)
            ms = _median_ms(samples)
            key = f"{view}_{width}x{height}_{'plume' if draw else 'no_plume'}"
            figures["views"][key] = {
                "frame_ms": round(ms, 1),
                "frames_per_s": round(1e3 / ms, 2),
                "range_ms": [round(1e3 * min(samples), 1), round(1e3 * max(samples), 1)],
            }
    figures["encode"] = _encode_ms(env, policy, flight, encode_frames)
    figures["trace_step_us"] = _trace_step_us(env, flight.trace)
    figures["sim_time_s"] = flight.time_s
    figures["particles"] = int(getattr(env.physics.plume, "n_particles", 0))
    return figures


def _encode_ms(env, policy, flight: _Flight, n: int) -> dict:
    """libx264's time per frame for real frames (composite, 1280 x 720, default crf and preset)."""
    from plumesim.render.renderer import MissionRenderer, hud_state
    from plumesim.render.video import h264_writer

    cfg = RenderConfig()
    vcfg = VideoConfig()
    with MissionRenderer(env, cfg) as renderer:
        frames = []
        for _ in range(n):
            time_step = flight.step()
            frames.append(renderer.render(env, policy, flight.trace, hud=hud_state(env, time_step, policy, speedup=10.0)))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bench.mp4")
        start = time.perf_counter()
        writer = h264_writer(path, cfg, vcfg)  # exactly what a video writes
        for f in frames:
            writer.send(f)
        writer.close()
        elapsed = time.perf_counter() - start
        size = os.path.getsize(path)
    return {
        "size": f"{cfg.width_px}x{cfg.height_px}",
        "crf": vcfg.crf,
        "preset": vcfg.preset,
        "ms_per_frame": round(1e3 * elapsed / n, 1),
        "bytes_per_frame": int(size / n),
    }


def _trace_step_us(env, trace, n: int = 2000) -> float:
    """The observer's work on a step with no frame due: recording the trail point."""
    physics = env.physics
    start = time.perf_counter()
    for _ in range(n):
        trace.record(physics.vehicle_position(), physics.heading(), "track_in", True)
    return round(1e6 * (time.perf_counter() - start) / n, 2)
