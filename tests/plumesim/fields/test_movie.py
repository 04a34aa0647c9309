"""Recorded plume movies (plumesim.fields.movie): the public datasets' HDF5 layout, image sequences and
videos, pixels placed in the world, the concentration scale and threshold, looping, and a mission flown."""

import math

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")
iio = pytest.importorskip("imageio.v3")

import tasks  # noqa: E402
from plumesim.fields.movie import open_movie, read_frames  # noqa: E402
from plumesim.fields.protocol import Field  # noqa: E402
from plumesim.mission.policy import PlannerPolicy  # noqa: E402
from plumesim.mission.registry import get_scenario  # noqa: E402


def _plif(path, nt=120, rows=60, cols=160, fps=15.0, source=(5, 30), seed=0, noise=0.003):
    """A jet's PLIF movie in the layout of the Crimaldi lab's files as plume-nav-sim reads them: an HDF5
    dataset of (frames, height, width) normalised float32 intensities, the frame rate in
    Attributes/imagingParameters/frameRate. A meandering, puffing plume from ``source`` (column, row)
    to the right, widening downstream; camera noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(nt)[:, None, None] / fps
    u = np.arange(cols)[None, None, :] - source[0]
    v = source[1] - np.arange(rows)[None, :, None]
    sigma = 1.5 + 0.12 * np.maximum(u, 0)
    meander = 4.0 * np.sin(2 * np.pi * (u - 10.0 * t) / 60.0) * np.clip(u / 100, 0, 1)
    puffs = 0.6 + 0.4 * np.sin(2 * np.pi * (u - 10.0 * t) / 17.0) ** 2
    intensity = (1.5 / sigma) * np.exp(-((v - meander) ** 2) / (2 * sigma**2)) * puffs * (u >= 0)
    intensity = np.clip(intensity + rng.normal(0.0, noise, intensity.shape), 0.0, 1.0).astype(np.float32)
    with h5py.File(path, "w") as f:
        f.create_dataset("dataset2", data=intensity, chunks=(1, rows, cols), compression="gzip")
        f.create_dataset("Attributes/imagingParameters/frameRate", data=np.array([[fps]]))
    return intensity


def _rot(deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


@pytest.mark.parametrize("rows_up", [False, True])
def test_pixels_are_placed_in_the_world(tmp_path, rows_up):
    rng = np.random.default_rng(1)
    frames = rng.uniform(0.0, 1.0, size=(3, 7, 9)).astype(np.float32)
    with h5py.File(tmp_path / "m.h5", "w") as f:
        f.create_dataset("frames", data=frames).attrs["fps"] = 5.0
    c0, r0, s, source, turn = 2.0, 3.0, 0.01 * 250.0, np.array([100.0, -20.0]), 30.0
    plume = open_movie(
        tmp_path / "m.h5",
        pixel_size_m=0.01,
        scale=250.0,
        time_scale=2.0,
        source_px=(c0, r0),
        source_xy_m=source,
        rotation_deg=turn,
        rows_up=rows_up,
        concentration_scale_gpm3=0.5,
    )
    assert isinstance(plume, Field) and plume.movie.seconds_per_frame == pytest.approx(0.4)
    rr, cc = np.meshgrid(np.arange(7), np.arange(9), indexing="ij")
    uv = np.c_[(cc.ravel() - c0) * s, ((rr.ravel() - r0) if rows_up else (r0 - rr.ravel())) * s]
    world = source + uv @ _rot(turn).T
    pts = np.c_[world, np.full(len(world), -10.0)]
    for k in range(3):  # every pixel centre, at each frame's time: the pixel's value
        plume.reset(np.random.default_rng(0))
        plume.step(t=0.0, dt=0.4 * k)
        np.testing.assert_allclose(plume.sample(pts), 0.5 * frames[k].ravel(), rtol=1e-6)
    plume.step(t=0.0, dt=0.1)  # a quarter of the way from frame 1 to 2 (at 0.5 s)
    plume.step(t=0.0, dt=0.5)
    np.testing.assert_allclose(plume.sample(pts), 0.5 * (0.75 * frames[1] + 0.25 * frames[2]).ravel(), rtol=1e-5)
    # halfway between two pixels of a row: their mean; beyond the frame: nothing
    mid = source + np.array([[(3.5 - c0) * s, ((4 - r0) if rows_up else (r0 - 4)) * s]]) @ _rot(turn).T
    plume.reset(np.random.default_rng(0))
    np.testing.assert_allclose(plume.sample(np.c_[mid, [-3.0]]), 0.5 * frames[0, 4, 3:5].mean(), rtol=1e-6)
    outside = source + np.array([[-(c0 + 1) * s, 0.0]]) @ _rot(turn).T
    assert plume.sample(np.c_[outside, [-3.0]])[0] == 0.0


def test_the_detection_level_sets_the_concentration_scale(tmp_path):
    frames = _plif(tmp_path / "plif.h5", nt=8)
    plume = open_movie(
        tmp_path / "plif.h5",
        pixel_size_m=0.74e-3,
        source_px=(5, 30),
        source_xy_m=(0.0, 0.0),
        threshold_gpm3=2e-3,
        detection_level=0.04,
        background=0.01,
    )
    info = plume.movie
    assert info.frame_rate_hz == 15.0  # from Attributes/imagingParameters/frameRate
    assert info.concentration_scale_gpm3 == pytest.approx(2e-3 / 0.04)
    assert info.detected_fraction == pytest.approx(np.mean(frames - 0.01 >= 0.04), abs=1e-3)
    # a pixel at the detection level (above the background) reads the threshold
    k, r, c = np.argwhere(np.abs(frames - 0.05) < 2e-3)[0]
    p = np.array([[(c - 5) * 0.74e-3, (30 - r) * 0.74e-3, -10.0]])
    plume.step(t=0.0, dt=k / 15.0)
    assert plume.sample(p)[0] == pytest.approx((frames[k, r, c] - 0.01) * 0.05, rel=1e-5)
    assert "8 frames of 160 x 60 px at 15 Hz" in info.describe()


def test_loop_hold_and_error_past_the_last_frame(tmp_path):
    frames = np.stack([np.full((4, 5), v, dtype=np.float32) for v in (0.1, 0.2, 0.3, 0.4)])
    with h5py.File(tmp_path / "m.h5", "w") as f:
        f["d"] = frames
    kw = dict(pixel_size_m=1.0, source_px=(0, 0), source_xy_m=(0.0, 0.0), frame_rate_hz=1.0, concentration_scale_gpm3=1.0)
    p = [[2.0, -2.0, -10.0]]
    looped, held, strict = (open_movie(tmp_path / "m.h5", outside_time=o, **kw) for o in ("loop", "hold", "error"))
    for plume in (looped, held, strict):
        plume.step(t=0.0, dt=4.5)  # 1.5 s past the last frame's 3 s
    assert looped.sample(p)[0] == pytest.approx(0.25) and held.sample(p)[0] == pytest.approx(0.4)
    with pytest.raises(ValueError, match=r"time 4.5 s is outside the file's \[0, 3\] s"):
        strict.sample(p)


def test_an_image_sequence_and_a_video_read_as_the_hdf5_does(tmp_path):
    frames = _plif(tmp_path / "plif.h5", nt=6, rows=32, cols=48, source=(2, 16), noise=0.0)  # H.264 wants sizes of 16s
    (tmp_path / "png").mkdir()
    for k, fr in enumerate(frames):  # 16-bit greyscale, as a camera's frames are kept
        iio.imwrite(tmp_path / "png" / f"frame_{k:05d}.png", np.round(fr * 65535).astype(np.uint16))
    kw = dict(pixel_size_m=1e-3, scale=1000.0, source_px=(2, 16), source_xy_m=(0.0, 0.0), concentration_scale_gpm3=1.0)
    a = open_movie(tmp_path / "plif.h5", **kw)
    b = open_movie(tmp_path / "png", frame_rate_hz=15.0, **kw)
    rng = np.random.default_rng(2)
    pts = np.c_[rng.uniform(0, 45, 300), rng.uniform(-14, 14, 300), np.full(300, -10.0)]
    for plume in (a, b):
        plume.step(t=0.0, dt=0.21)
    np.testing.assert_allclose(b.sample(pts), a.sample(pts), atol=1.0 / 65535)
    # a video (lossy H.264: a few percent), its frame rate from the file
    iio.imwrite(tmp_path / "m.mp4", np.round(frames * 255).astype(np.uint8)[..., None].repeat(3, axis=-1), fps=15)
    video, rate, _ = read_frames(tmp_path / "m.mp4")
    assert rate == pytest.approx(15.0) and video.shape == (6, 32, 48)
    assert np.abs(video - frames).mean() < 0.02
    with pytest.raises(ValueError, match="does not give its frame rate: pass frame_rate_hz"):
        open_movie(tmp_path / "png", **kw)


def test_a_layer_at_the_mission_depth(tmp_path):
    with h5py.File(tmp_path / "m.h5", "w") as f:
        f["d"] = np.ones((2, 3, 3), dtype=np.float32)
    plume = open_movie(
        tmp_path / "m.h5",
        pixel_size_m=1.0,
        source_px=(1, 1),
        source_xy_m=(0.0, 0.0),
        frame_rate_hz=1.0,
        concentration_scale_gpm3=1.0,
        depth_m=10.0,
        thickness_m=4.0,
    )
    np.testing.assert_array_equal(
        plume.sample([[0.0, 0.0, -10.0], [0.0, 0.0, -11.9], [0.0, 0.0, -12.1], [0.0, 0.0, -7.0]]), [1.0, 1.0, 0.0, 0.0]
    )


def test_bad_movies_and_arguments_are_refused(tmp_path):
    with h5py.File(tmp_path / "two.h5", "w") as f:
        f["a"] = np.zeros((2, 3, 3), dtype=np.float32)
        f["b"] = np.zeros((2, 3, 3), dtype=np.float32)
        f["flat"] = np.zeros((3, 3), dtype=np.float32)
    kw = dict(pixel_size_m=1.0, source_px=(1, 1), source_xy_m=(0.0, 0.0), frame_rate_hz=1.0)
    with pytest.raises(ValueError, match=r"2 3-D dataset\(s\) \(a, b\): pass dataset=NAME"):
        open_movie(tmp_path / "two.h5", **kw)
    with pytest.raises(ValueError, match=r"two.h5:flat has shape \(3, 3\): a movie is 3-D"):
        open_movie(tmp_path / "two.h5", dataset="flat", **kw)
    with pytest.raises(ValueError, match="the file does not give its frame rate"):
        open_movie(tmp_path / "two.h5", dataset="a", **{**kw, "frame_rate_hz": None})
    with pytest.raises(ValueError, match=r"source_px = \(7, 1\): outside the 3 x 3 px frame"):
        open_movie(tmp_path / "two.h5", dataset="a", **{**kw, "source_px": (7, 1)})
    with pytest.raises(ValueError, match=r"pixel_size_m = -1: must be a finite number > 0"):
        open_movie(tmp_path / "two.h5", dataset="a", **{**kw, "pixel_size_m": -1})
    with pytest.raises(ValueError, match=r"axes = 'tyy'"):
        open_movie(tmp_path / "two.h5", dataset="a", axes="tyy", **kw)
    with pytest.raises(ValueError, match="give both"):
        open_movie(tmp_path / "two.h5", dataset="a", depth_m=10.0, **kw)
    with pytest.raises(FileNotFoundError, match="no such movie"):
        open_movie(tmp_path / "none.h5", **kw)


def test_a_mission_flies_in_a_plif_movie(tmp_path):
    # The flume's 12 cm x 4 cm become 474 m x 178 m (scale 4000), its 8 s 480 s of mission (time scale 60, looped);
    # the source pixel is placed on the straight scenario's source, the rightward axis along the world's x.
    _plif(tmp_path / "10302017_10cms_bounded.h5")
    scenario = get_scenario("straight")
    plume = open_movie(
        tmp_path / "10302017_10cms_bounded.h5",
        pixel_size_m=0.74e-3,
        scale=4000.0,
        time_scale=60.0,
        source_px=(5, 30),
        source_xy_m=scenario.plume.source[:2],
        threshold_gpm3=scenario.chem_sensor.threshold_gpm3,
        detection_level=0.05,
    )
    env = tasks.load("straight", seed=0, plume=plume)
    policy = PlannerPolicy("dual")
    ts = env.reset()
    first, readings = None, 0
    while not ts.last():
        ts = env.step(policy(ts))
        reading = np.r_[ts.observation["chem_left"], ts.observation["chem_right"]]
        if readings < 300:  # the sensors read the movie (noiseless sensors: exactly)
            np.testing.assert_array_equal(reading, plume.sample(env.physics.chem_positions()))
            readings += 1
        if first is None and np.any(ts.observation["chem_detected"] > 0.5):
            first = float(ts.observation["time"][0])
    assert env.task.end_reason == "declared", env.task.end_reason
    error = math.dist(env.task.declared_xy, env.task.source_xy)
    assert 60.0 < first < 200.0 and error < 10.0, (first, error)
