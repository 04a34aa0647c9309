"""Off-screen rendering under EGL: a short clip encoded and decoded, the plume really in the image, the HUD, the backend errors."""

import math
import os
import re
import subprocess
import sys
import types
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

import tasks
from plumesim.mission.missions import run_mission
from plumesim.mission.policy import PlannerPolicy
from plumesim.render.backend import RenderBackendError, probe_backend
from plumesim.render.config import RenderConfig, VideoConfig
from plumesim.render.hud import HudState, Panel, draw_hud
from plumesim.render.renderer import MissionRenderer, hud_state, layout
from plumesim.render.video import MissionVideo
from plumesim.validation import ConfigError

ROOT = Path(__file__).resolve().parents[3]
SCRIPT = ROOT / "scripts" / "render_video.py"

# A small composite: overview 192 x 192 on the left, chase and top-down 128 x 96 on the right.
SMALL = RenderConfig(width_px=320, height_px=192, max_particles_overview=3000, max_particles_local=800)
CLIP = VideoConfig(fps=10.0, speedup=5.0, hold_end_s=0.5)
CLIP_END_S = 6.0


def _decode(path):
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    frames = [np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in reader]
    return meta, frames


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """A 6 s mission at the start (Find-Plume) rendered at 5x, 10 fps: 13 scheduled frames and a 0.5 s hold."""
    out = tmp_path_factory.mktemp("clip")
    env = tasks.load("straight", seed=0, time_limit=CLIP_END_S)
    policy = PlannerPolicy("dual")
    video = MissionVideo(out / "clip.mp4", render_config=SMALL, video_config=CLIP, frames_dir=out / "stills", title="test")
    with video:
        summary, _ = run_mission(env, policy, task="straight", strategy="dual", seed=0, on_step=video)
    return env, policy, video.close(), summary, out


def test_clip_decodes_with_the_scheduled_frames(clip):
    env, _, result, summary, out = clip
    meta, frames = _decode(out / "clip.mp4")
    assert tuple(meta["size"]) == (320, 192) and meta["fps"] == pytest.approx(10.0)
    # Frames at 0, 0.5, ..., 6.0 s of simulated time (speedup 5 / 10 fps), then 5 held frames.
    assert len(frames) == result.frames == 13 + 5
    # The episode ends at 6.0 s, on a scheduled frame: that frame is the final state, held.
    assert summary["sim_time_s"] == CLIP_END_S and result.rendered == 13 and result.stills == 13
    assert result.size_bytes == (out / "clip.mp4").stat().st_size > 0
    assert not list(out.glob(".*")), "a temporary file was left behind"
    assert "llvmpipe" in result.gl_renderer or result.gl_renderer  # named, whatever it is


def test_decoded_frames_are_the_rendered_ones_in_order(clip):
    *_, out = clip
    _, frames = _decode(out / "clip.mp4")
    stills = sorted((out / "stills").glob("frame_*.png"))
    times = [float(p.stem.split("_t")[1].rstrip("s")) for p in stills]
    assert times[:13] == pytest.approx(np.arange(13) * 0.5)

    def psnr(frame, still_index):
        still = np.asarray(Image.open(stills[still_index])).astype(float)
        return 10 * math.log10(255.0**2 / np.mean((frame.astype(float) - still) ** 2))

    for i in (1, 6, 11):
        own = psnr(frames[i], i)
        assert own > 30.0, (i, own)  # H.264 (crf 26) of the same picture: 32 dB here
        assert own > max(psnr(frames[i], i - 1), psnr(frames[i], i + 1)) + 1.0  # its neighbours: 28 dB
    # The held frames repeat the final state.
    assert np.abs(frames[-1].astype(int) - frames[-4].astype(int)).mean() < 1.0


def test_frames_change_over_time_in_the_views(clip):
    *_, out = clip
    _, frames = _decode(out / "clip.mp4")
    chase = (slice(0, 96), slice(192, 320))
    topdown = (slice(96, 192), slice(192, 320))
    for region in (chase, topdown):
        held = np.abs(frames[-1][region].astype(int) - frames[-2][region].astype(int)).mean()
        assert held < 0.2  # the same picture twice: only the encoder's noise
        for k in (6, 12):
            diff = np.abs(frames[k][region].astype(int) - frames[0][region].astype(int)).mean()
            assert diff > 1.0, (k, diff)  # 6-12 m of travel move the seabed's squares across the following views


def _overview_pixel(x, y, height_px, view_m):
    """Where world (x, y) appears in the orthographic overview (centred on (250, 0), view_m high)."""
    px = (x - 250.0) / view_m * height_px + height_px / 2
    py = height_px / 2 - y / view_m * height_px
    return px, py


def test_plume_particles_reach_the_image_where_the_plume_is(clip):
    env, policy, *_ = clip
    frames = {}
    for draw in (True, False):
        cfg = RenderConfig(width_px=320, height_px=192, draw_plume=draw, hud=False, max_particles_overview=3000)
        with MissionRenderer(env, cfg) as renderer:
            from plumesim.render.scene import MissionTrace

            frames[draw] = renderer.render(env, policy, MissionTrace(cfg)).astype(int)
            assert renderer.decorator.dropped_geoms == 0  # the scenes have room for every decoration
    changed = np.abs(frames[True][:, :192] - frames[False][:, :192]).sum(axis=2) > 40
    rows, cols = np.nonzero(changed)
    assert len(rows) > 300, len(rows)  # the overview's plume covers hundreds of its pixels
    # Every changed pixel lies on the plume: x from the source (50 m) to the domain's end, |y| < 30 m.
    view_m = 2 * 650.0 * math.tan(math.radians(22.5))  # the overview's 45 deg from 650 m above the mission depth
    x0, y_top = _overview_pixel(45.0, 30.0, 192, view_m)
    _, y_bottom = _overview_pixel(45.0, -30.0, 192, view_m)
    assert cols.min() >= x0 - 1 and rows.min() >= y_top - 1 and rows.max() <= y_bottom + 1
    # and it fills the plume's length: changes from near the source to beyond x = 400 m.
    assert cols.min() <= _overview_pixel(80.0, 0, 192, view_m)[0]
    assert cols.max() >= _overview_pixel(400.0, 0, 192, view_m)[0]


def test_chase_view_shows_particles_when_in_the_plume():
    env = tasks.load("straight", seed=0)
    env.reset()
    env.physics.place_vehicle((300.0, 0.0, -10.0), math.pi, 2.0)  # on the centreline, heading up-flow
    env.physics.forward()
    policy = PlannerPolicy("dual")
    from plumesim.render.scene import MissionTrace

    out = {}
    for draw in (True, False):
        cfg = RenderConfig(width_px=160, height_px=120, view="chase", draw_plume=draw, hud=False)
        with MissionRenderer(env, cfg) as renderer:
            out[draw] = renderer.render(env, policy, MissionTrace(cfg)).astype(int)
    changed = (np.abs(out[True] - out[False]).sum(axis=2) > 40).mean()
    assert changed > 0.02, changed  # inside the plume the particles cover a few per cent of the chase view (4.5 %)


def test_layout_and_hud_values(clip):
    env, policy, *_ = clip
    panels = layout(SMALL)
    assert [(p.view, p.x, p.y, p.width, p.height) for p in panels] == [
        ("overview", 0, 0, 192, 192),
        ("chase", 192, 0, 128, 96),
        ("topdown", 192, 96, 128, 96),
    ]
    assert layout(RenderConfig(width_px=640, height_px=480, view="chase"))[0] == Panel("chase", 0, 0, 640, 480)
    step = types.SimpleNamespace(observation=env.task.get_observation(env.physics))
    state = hud_state(env, step, policy, speedup=5.0)
    x, y = env.physics.vehicle_position()[:2]
    assert state.distance_to_source_m == pytest.approx(math.hypot(x - 50.0, y), abs=1e-6)
    assert state.behaviour == "find_plume" and state.cl_dir_deg is None and state.declared_xy is None
    assert state.threshold_gpm3 == env.task.scenario.chem_sensor.threshold_gpm3


def _bar_pixels(frame, rgb):
    return int(np.all(np.abs(frame.astype(int) - rgb) < 8, axis=2).sum())


def test_hud_sensor_bars_grow_with_the_reading():
    panels = [Panel("overview", 0, 0, 720, 720)]
    base = dict(
        time_s=12.3,
        speedup=10.0,
        behaviour="track_in",
        sub_behaviour="left",
        detect_left=True,
        detect_right=True,
        threshold_gpm3=4e-4,
        cl_dir_deg=181.0,
        distance_to_source_m=100.0,
    )
    counts = []
    for c in (1e-3, 1e-2, 1e-1):
        frame = np.zeros((720, 720, 3), dtype=np.uint8)
        draw_hud(frame, panels, HudState(c_left=c, c_right=c / 10, **base), (1e-4, 0.3))
        counts.append((_bar_pixels(frame, (235, 60, 60)), _bar_pixels(frame, (60, 210, 90))))
    left = [c[0] for c in counts]
    right = [c[1] for c in counts]
    assert left[0] < left[1] < left[2] and right[0] < right[1] < right[2]
    # log scale: each decade adds the same length (within a pixel column of 12 px)
    assert abs((left[2] - left[1]) - (left[1] - left[0])) <= 2 * 12
    # no detection: the bar is grey, not the sensor's colour
    frame = np.zeros((720, 720, 3), dtype=np.uint8)
    draw_hud(frame, panels, HudState(c_left=1e-2, c_right=1e-2, **{**base, "detect_left": False}), (1e-4, 0.3))
    assert _bar_pixels(frame, (235, 60, 60)) < left[1] // 4


def test_render_config_rejects_bad_values():
    with pytest.raises(ConfigError, match=r"RenderConfig.width_px = 641: must be even"):
        RenderConfig(width_px=641)
    with pytest.raises(ConfigError, match=r"RenderConfig.view = 'side': must be one of 'composite'"):
        RenderConfig(view="side")
    with pytest.raises(ConfigError, match=r"RenderConfig.width_px = 480: must be >= height_px \+ 16 = 496"):
        RenderConfig(width_px=480, height_px=480)
    with pytest.raises(ConfigError, match=r"RenderConfig.colour_range_gpm3 = \(0.0, 1.0\): must be > 0"):
        RenderConfig(colour_range_gpm3=(0.0, 1.0))
    with pytest.raises(ConfigError, match=r"VideoConfig.fps = 0.0: must be in \[1, 240\]"):
        VideoConfig(fps=0.0)
    with pytest.raises(ConfigError, match=r"VideoConfig.preset = 'quick'"):
        VideoConfig(preset="quick")


def test_probe_names_the_renderer():
    info = probe_backend()
    assert info.backend == os.environ.get("MUJOCO_GL", "").lower()
    assert info.renderer and info.version
    assert info.software == ("llvmpipe" in info.renderer.lower() or "softpipe" in info.renderer.lower())
    assert info.renderer in info.describe()


def test_backend_error_message():
    err = RenderBackendError("egl", "libEGL was not found")
    text = str(err)
    assert text.startswith("cannot render off-screen with MUJOCO_GL=egl: libEGL was not found\n")
    assert "MUJOCO_GL=osmesa" in text and "GPU" in text and err.backend == "egl"


def _script(*args, env=None):
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, **(env or {})},
        cwd=ROOT,
    )


@pytest.mark.parametrize(
    ("variables", "reason"),
    [
        # An EGL device that cannot exist: MuJoCo's EGL backend refuses it before touching a driver.
        ({"MUJOCO_GL": "egl", "MUJOCO_EGL_DEVICE_ID": "9999"}, "MUJOCO_EGL_DEVICE_ID environment variable must be an integer"),
        ({"MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "glx"}, "PYOPENGL_PLATFORM"),
        ({"MUJOCO_GL": "nonsense"}, "not a value MuJoCo and dm_control accept"),
    ],
)
def test_bad_backend_gives_a_clear_error(tmp_path, variables, reason):
    proc = _script("--duration", "1", "--out", str(tmp_path / "x.mp4"), env=variables)
    assert proc.returncode == 3, proc.stderr
    backend = variables["MUJOCO_GL"]
    assert proc.stderr.startswith(f"error: cannot render off-screen with MUJOCO_GL={backend}: "), proc.stderr
    assert reason in proc.stderr
    assert "MUJOCO_GL=osmesa" in proc.stderr and "a machine with a GPU" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.splitlines()) <= 3
    assert not (tmp_path / "x.mp4").exists()


def test_script_writes_the_video_and_reports(tmp_path):
    out = tmp_path / "m.mp4"
    proc = _script(
        "--duration",
        "3",
        "--speedup",
        "3",
        "--fps",
        "10",
        "--width",
        "256",
        "--height",
        "144",
        "--camera",
        "composite",
        "--hold",
        "0.5",
        "--out",
        str(out),
        "--frames",
        str(tmp_path / "png"),
        "--no-progress",
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("MUJOCO_GL=egl: GL_RENDERER ")
    # 0, 0.3, ..., 3.0 s: 11 frames, the last held for 0.5 s: 5 more.
    assert lines[-1].startswith("16 frames in ") and " s of wall time: " in lines[-1] and "GL_RENDERER" in lines[-1]
    assert "wrote 11 PNG stills" in proc.stdout
    _, frames = _decode(out)
    assert len(frames) == 16 and frames[0].shape == (144, 256, 3)
    assert np.abs(frames[-1].astype(int) - frames[10].astype(int)).mean() < 1.0
    assert len(list((tmp_path / "png").glob("frame_*.png"))) == 11


def test_video_ends_on_the_last_state_between_scheduled_frames(tmp_path):
    env = tasks.load("straight", seed=2, time_limit=2.2)
    video = MissionVideo(
        tmp_path / "v.mp4",
        render_config=SMALL,
        frames_dir=tmp_path / "png",
        video_config=VideoConfig(fps=10.0, speedup=5.0, hold_end_s=0.2),
    )
    with video:
        run_mission(env, PlannerPolicy("dual"), task="straight", strategy="dual", seed=2, on_step=video)
    result = video.close()
    # 0, 0.5, ..., 2.0 s on the schedule, the last state at 2.2 s once, held for 2 frames.
    assert (result.frames, result.rendered, result.sim_end_s) == (5 + 1 + 2, 6, pytest.approx(2.2))
    assert sorted(p.name for p in (tmp_path / "png").iterdir())[-1] == "frame_00005_t00002.2s.png"
    assert len(_decode(tmp_path / "v.mp4")[1]) == 8


def test_mission_ending_before_the_start_is_an_error(tmp_path):
    env = tasks.load("straight", seed=2, time_limit=1.0)
    video = MissionVideo(tmp_path / "late.mp4", render_config=SMALL, video_config=VideoConfig(start_s=5.0))
    run_mission(env, PlannerPolicy("dual"), task="straight", strategy="dual", seed=2, on_step=video)
    with pytest.raises(ValueError, match=r"no frame fell due: the mission ended at 1.0 s, before start_s = 5 s"):
        video.close()
    assert not list(tmp_path.iterdir())  # the temporary file is gone


def test_script_exits_2_when_the_mission_ends_before_start(tmp_path):
    # regression: the error escaped from the with-block's close() as a traceback (exit 1)
    out = tmp_path / "late.mp4"
    proc = _script("--start", "800", "--duration", "1", "--out", str(out), "--no-progress")  # declared at 669.5 s
    assert proc.returncode == 2, proc.stderr
    ended = re.search(r"error: no frame fell due: the mission ended at (\d+\.\d) s, before start_s = 800 s", proc.stderr)
    assert ended and float(ended.group(1)) < 800.0, proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_script_rejects_bad_arguments():
    proc = _script("--width", "641")
    assert proc.returncode == 2 and "RenderConfig.width_px = 641: must be even" in proc.stderr
    proc = _script("--out", "video.avi")
    assert proc.returncode == 2 and "--out 'video.avi': must end in .mp4" in proc.stderr


def test_rendering_is_not_on_the_mission_path():
    code = (
        "import sys, tasks\n"
        "from plumesim.mission.missions import run_mission\n"
        "from plumesim.mission.policy import PlannerPolicy\n"
        "env = tasks.load('straight', seed=1, time_limit=0.5)\n"
        "run_mission(env, PlannerPolicy('dual'), task='straight', strategy='dual', seed=1)\n"
        "print(sorted(m for m in sys.modules if m.startswith('plumesim.render')))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"
