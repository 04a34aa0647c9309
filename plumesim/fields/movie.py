"""Recorded plume movies: 2-D concentration frames (PLIF, DNS slices, smoke videos) as a plume field.

The odour-navigation community's datasets are movies in pixels: planar laser-induced fluorescence
of a jet in a flume (the Crimaldi lab's HDF5 layout, as plume-nav-sim reads it), slices of direct
numerical simulations, smoke videos. :func:`open_movie` reads one into a
:class:`plumesim.fields.gridded.GriddedPlume`, a horizontal slice of concentration that every
strategy can fly in (``tasks.load(task, plume=movie)``):

- frames from an HDF5 dataset, an image sequence or a video file; integer pixels are scaled to
  [0, 1] and colour frames become luma (Rec. 601);
- pixel (c, r) lies ``pixel_size_m * scale`` metres a pixel from the source pixel ``source_px``,
  placed at ``source_xy_m`` and turned by ``rotation_deg``;
- frame k is at ``k / frame_rate_hz * time_scale`` s, linear between frames; past the last frame
  the movie loops, holds or raises (``outside_time``);
- ``c = concentration_scale_gpm3 * max(intensity - background, 0)`` (g m-3); by default an
  intensity ``detection_level`` above the background reads the sensor's threshold;
- the slice is the same at every depth, or only within ``thickness_m`` of ``depth_m``.

A point value; zero outside the frame. Everything is checked before the frames are read: ``ValueError`` naming the argument, the file's layout or what is missing.
docs/guide/plume_movies.md, "The mapping, the scale and the threshold", gives the mapping in full.
"""

from __future__ import annotations

import dataclasses
import glob
import math
from pathlib import Path

import numpy as np

__all__ = ["open_movie", "read_frames", "MovieInfo", "IMAGE_SUFFIXES", "FRAME_RATE_PATHS"]

IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".mpg", ".mpeg")
HDF5_SUFFIXES = (".h5", ".hdf5", ".hdf", ".he5")
FRAME_RATE_PATHS = ("Attributes/imagingParameters/frameRate",)
"""Where an HDF5 movie may hold its frame rate (the Crimaldi lab's layout), besides a dataset
attribute ``fps``, ``frame_rate`` or ``frame_rate_hz``."""


@dataclasses.dataclass(frozen=True)
class MovieInfo:
    """What was read of a movie and how it sits in the world."""

    source: str
    frames: int
    height_px: int
    width_px: int
    frame_rate_hz: float
    metres_per_pixel: float
    """``pixel_size_m * scale``: a pixel's side in the world."""
    seconds_per_frame: float
    """Mission seconds between frames (``time_scale / frame_rate_hz``)."""
    concentration_scale_gpm3: float
    background: float
    detected_fraction: float
    """The fraction of the movie's pixels x frames at or above the detection threshold."""
    extent_m: tuple[float, float]
    """The frame's width and height in the world (m)."""

    def describe(self) -> str:
        """What was read, in one line.

        Returns:
            The line.
        """
        w, h = self.extent_m
        return (
            f"{self.source}: {self.frames} frames of {self.width_px} x {self.height_px} px at {self.frame_rate_hz:g} Hz; "
            f"{self.metres_per_pixel:g} m a pixel ({w:.0f} m x {h:.0f} m), {self.seconds_per_frame:g} s a frame "
            f"({self.frames * self.seconds_per_frame:.0f} s); c = {self.concentration_scale_gpm3:g} g m-3 per unit above "
            f"{self.background:g}; {100 * self.detected_fraction:.1f} % of pixels x frames detected"
        )


def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a finite number > 0") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {value!r}: must be a finite number > 0")
    return v


def _normalise(frames: np.ndarray) -> np.ndarray:
    """Frames as float32 intensities: integers over their type's range, colour as Rec. 601 luma."""
    if frames.ndim == 4:  # (t, y, x, channels)
        if frames.shape[-1] not in (3, 4):
            raise ValueError(f"frames have {frames.shape[-1]} channels: expected grey, RGB or RGBA")
        scale = float(np.iinfo(frames.dtype).max) if np.issubdtype(frames.dtype, np.integer) else 1.0
        rgb = frames[..., :3].astype(np.float32) / np.float32(scale)
        return rgb @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
    if np.issubdtype(frames.dtype, np.integer):
        return frames.astype(np.float32) / np.float32(np.iinfo(frames.dtype).max)
    if np.issubdtype(frames.dtype, np.floating):
        return frames.astype(np.float32, copy=False)
    raise ValueError(f"frames of type {frames.dtype}: expected integer or floating-point pixels")


def _hdf5(path: Path, dataset, axes: str, first: int, stop, every: int):
    import h5py

    with h5py.File(path, "r") as f:
        if dataset is None:
            found = []
            f.visititems(lambda name, obj: found.append(name) if isinstance(obj, h5py.Dataset) and obj.ndim == 3 else None)
            if len(found) != 1:
                raise ValueError(
                    f"{path}: {'no' if not found else len(found)} 3-D dataset(s) ({', '.join(found) or 'none'}): "
                    "pass dataset=NAME (the movie's frames)"
                )
            dataset = found[0]
        if dataset not in f or not isinstance(f[dataset], h5py.Dataset):
            raise ValueError(f"{path}: no dataset {dataset!r}")
        d = f[dataset]
        if d.ndim != 3:
            raise ValueError(f"{path}:{dataset} has shape {d.shape}: a movie is 3-D ({axes})")
        t_axis = axes.index("t")
        n = d.shape[t_axis]
        index = [slice(None)] * 3
        index[t_axis] = slice(first, n if stop is None else min(int(stop), n), every)
        if first >= n:
            raise ValueError(f"frames = ({first}, {stop}): the movie has {n} frames")
        frames = np.transpose(d[tuple(index)], [axes.index(a) for a in "tyx"])
        rate = None
        for key in ("fps", "frame_rate", "frame_rate_hz"):
            if key in d.attrs:
                rate = float(np.asarray(d.attrs[key]).ravel()[0])
        for where in FRAME_RATE_PATHS:
            if rate is None and where in f:
                rate = float(np.asarray(f[where]).ravel()[0])
    return frames, rate, f"{path}:{dataset}"


def _images(path, first: int, stop, every: int):
    import imageio.v3 as iio

    p = Path(path)
    files = sorted(p.iterdir()) if p.is_dir() else sorted(Path(f) for f in glob.glob(str(path)))
    files = [f for f in files if f.suffix.lower() in IMAGE_SUFFIXES]
    if not files:
        raise ValueError(f"{path}: no frames (a folder or glob of {', '.join(IMAGE_SUFFIXES)} files)")
    chosen = files[first:stop:every]
    if not chosen:
        raise ValueError(f"frames = ({first}, {stop}): the sequence has {len(files)} frames")
    frames = [np.asarray(iio.imread(f)) for f in chosen]
    shapes = {fr.shape for fr in frames}
    if len(shapes) != 1:
        raise ValueError(f"{path}: the frames differ in size ({sorted(shapes)})")
    return np.stack(frames), None, str(path)


def _video(path: Path, first: int, stop, every: int):
    import imageio.v3 as iio

    rate = iio.immeta(path).get("fps")
    frames = []
    for k, fr in enumerate(iio.imiter(path)):
        if stop is not None and k >= stop:
            break
        if k >= first and (k - first) % every == 0:
            frames.append(np.asarray(fr))
    if not frames:
        raise ValueError(f"frames = ({first}, {stop}): the video has fewer frames")
    return np.stack(frames), (float(rate) if rate else None), str(path)


def read_frames(path, *, dataset: str | None = None, axes: str = "tyx", frames=(0, None), every: int = 1):
    """Read the frames of a movie.

    Integer pixels are divided by their type's largest value; colour frames become luma (Rec. 601).

    Args:
        path: an HDF5 file, a video (through imageio's ffmpeg), or a folder (or glob pattern) of
            PNG / TIFF / JPEG frames in name order.
        dataset: an HDF5 file's 3-D dataset; None for the file's only one.
        axes: the dataset's axis order, the letters t, y, x.
        frames: ``(first, stop)``; stop None for the last.
        every: read every k-th frame.

    Returns:
        ``(frames, rate, name)``: float32 intensities ``(t, rows, columns)``, the frame rate (Hz;
        None where the file does not say) and the movie's name.

    Raises:
        ValueError: a bad argument, an unknown format or a frame that is not finite.
        FileNotFoundError: no such file.
    """
    if sorted(axes) != ["t", "x", "y"]:
        raise ValueError(f"axes = {axes!r}: must order the letters t, y, x (e.g. 'tyx', 'yxt')")
    try:
        first, stop = (None if v is None else int(v) for v in frames)
    except (TypeError, ValueError):
        raise ValueError(f"frames = {frames!r}: must be (first, stop), stop None for the last") from None
    first = first or 0
    if first < 0 or (stop is not None and stop <= first) or int(every) < 1:
        raise ValueError(f"frames = {frames!r}, every = {every!r}: need 0 <= first < stop and every >= 1")
    p = Path(path)
    if p.is_dir() or any(ch in str(path) for ch in "*?["):
        raw, rate, name = _images(path, first, stop, int(every))
    elif not p.exists():
        raise FileNotFoundError(f"{p}: no such movie (an HDF5 file, a video, a folder of frames)")
    elif p.suffix.lower() in HDF5_SUFFIXES:
        raw, rate, name = _hdf5(p, dataset, axes, first, stop, int(every))
    elif p.suffix.lower() in VIDEO_SUFFIXES:
        raw, rate, name = _video(p, first, stop, int(every))
    else:
        raise ValueError(
            f"{p}: a movie is an HDF5 file ({', '.join(HDF5_SUFFIXES)}), a video ({', '.join(VIDEO_SUFFIXES)}) "
            "or a folder of frames"
        )
    frames_out = _normalise(np.asarray(raw))
    if frames_out.ndim != 3 or min(frames_out.shape) < 1:
        raise ValueError(f"{name}: frames of shape {frames_out.shape}: expected (t, rows, columns)")
    if not np.all(np.isfinite(frames_out)):
        raise ValueError(f"{name}: {int(np.sum(~np.isfinite(frames_out)))} pixel(s) are not finite")
    return frames_out, rate, name


def open_movie(
    path,
    *,
    pixel_size_m: float,
    source_px,
    source_xy_m,
    frame_rate_hz: float | None = None,
    rotation_deg: float = 0.0,
    scale: float = 1.0,
    time_scale: float = 1.0,
    rows_up: bool = False,
    threshold_gpm3: float = 1e-3,
    detection_level: float = 0.05,
    concentration_scale_gpm3: float | None = None,
    background: float = 0.0,
    outside_time: str = "loop",
    depth_m: float | None = None,
    thickness_m: float | None = None,
    dataset: str | None = None,
    axes: str = "tyx",
    frames=(0, None),
    every: int = 1,
):
    """Read a plume movie as a :class:`~plumesim.fields.gridded.GriddedPlume`.

    docs/guide/plume_movies.md, "The mapping, the scale and the threshold", gives the mapping.

    Args:
        path: an HDF5 file, a video, a folder (or glob) of frames.
        pixel_size_m: a pixel's side in the recording (m).
        source_px: the source's pixel (column, row), row 0 at the top unless ``rows_up``.
        source_xy_m: where the source is in the world (m): the scenario's source, which the task scores against.
        frame_rate_hz: the recording's frame rate; default the file's (HDF5 attribute, video metadata).
        rotation_deg: the movie's rightward axis in the world, counter-clockwise from the world's x (deg).
        scale: world metres per metre of the recording.
        time_scale: mission seconds per second of the recording.
        rows_up: row 0 is the bottom of the picture (the movie's v axis points along its rows).
        threshold_gpm3: the sensor's detection threshold (g m-3) that ``detection_level`` maps to.
        detection_level: the intensity above ``background`` a sensor detects (where no
            ``concentration_scale_gpm3`` is given).
        concentration_scale_gpm3: g m-3 per unit of intensity above the background; overrides the detection level.
        background: the intensity of no tracer (the camera's floor), subtracted.
        outside_time: past the last frame: 'loop', 'hold' or 'error'.
        depth_m: the depth of the layer the slice holds in (m); None (with ``thickness_m``): every depth.
        thickness_m: the layer's thickness (m): the slice holds within ``thickness_m / 2`` of ``depth_m``.
        dataset: an HDF5 file's 3-D dataset (:func:`read_frames`).
        axes: an HDF5 dataset's axis order (:func:`read_frames`).
        frames: ``(first, stop)``, the frames read (:func:`read_frames`).
        every: read every k-th frame (:func:`read_frames`).

    Returns:
        The plume, with :attr:`movie` (a :class:`MovieInfo`).

    Raises:
        ValueError: a bad argument or layout, before the frames are read.
        FileNotFoundError: no such file.
    """
    from plumesim.fields.gridded import OUTSIDE_TIME, GriddedPlume, PlaneFrame

    pixel_size_m, scale, time_scale = (
        _positive("pixel_size_m", pixel_size_m),
        _positive("scale", scale),
        _positive("time_scale", time_scale),
    )
    threshold_gpm3, detection_level = _positive("threshold_gpm3", threshold_gpm3), _positive("detection_level", detection_level)
    if concentration_scale_gpm3 is not None:
        concentration_scale_gpm3 = _positive("concentration_scale_gpm3", concentration_scale_gpm3)
    if frame_rate_hz is not None:
        frame_rate_hz = _positive("frame_rate_hz", frame_rate_hz)
    if not (math.isfinite(float(background)) and 0.0 <= float(background) < 1.0):
        raise ValueError(f"background = {background!r}: must be in [0, 1) (an intensity)")
    if outside_time not in OUTSIDE_TIME:
        raise ValueError(f"outside_time = {outside_time!r}: must be one of {', '.join(map(repr, OUTSIDE_TIME))}")
    if (depth_m is None) != (thickness_m is None):
        raise ValueError(f"depth_m = {depth_m!r}, thickness_m = {thickness_m!r}: give both (a layer) or neither (every depth)")
    if depth_m is not None:
        depth_m, thickness_m = float(depth_m), _positive("thickness_m", thickness_m)
    try:
        c0, r0 = (float(v) for v in source_px)
        sx, sy = (float(v) for v in source_xy_m)
    except (TypeError, ValueError):
        raise ValueError(f"source_px = {source_px!r}, source_xy_m = {source_xy_m!r}: must be (column, row) and (x, y)") from None
    frame = PlaneFrame((sx, sy), rotation_deg)  # checks the numbers
    intensity, rate, name = read_frames(path, dataset=dataset, axes=axes, frames=frames, every=every)
    if frame_rate_hz is None:
        if rate is None:
            raise ValueError(f"{name}: the file does not give its frame rate: pass frame_rate_hz")
        frame_rate_hz = _positive(f"{name}: the file's frame rate", rate)
    nt, rows, cols = intensity.shape
    if not (0 <= c0 <= cols - 1 and 0 <= r0 <= rows - 1):
        raise ValueError(f"source_px = {source_px!r}: outside the {cols} x {rows} px frame")
    step = pixel_size_m * scale
    if concentration_scale_gpm3 is None:
        concentration_scale_gpm3 = threshold_gpm3 / detection_level
    c = np.maximum(intensity - np.float32(background), np.float32(0.0)) * np.float32(concentration_scale_gpm3)
    detected = float(np.mean(c >= np.float32(threshold_gpm3)))
    u = (np.arange(cols) - c0) * step
    v = (np.arange(rows) - r0) * step if rows_up else (r0 - np.arange(rows)) * step
    t = np.arange(nt) * (time_scale / frame_rate_hz) if nt > 1 else None
    z = None
    if depth_m is not None:
        z = np.array([-abs(depth_m) - thickness_m / 2.0, -abs(depth_m) + thickness_m / 2.0])
        c = np.repeat(c[:, None], 2, axis=1)
    plume = GriddedPlume(c if t is not None else c[0], u, v, z, t, outside_time=outside_time, name=name, frame=frame)
    plume.movie = MovieInfo(
        source=name,
        frames=nt,
        height_px=rows,
        width_px=cols,
        frame_rate_hz=float(frame_rate_hz),
        metres_per_pixel=step,
        seconds_per_frame=time_scale / frame_rate_hz,
        concentration_scale_gpm3=float(concentration_scale_gpm3),
        background=float(background),
        detected_fraction=detected,
        extent_m=(cols * step, rows * step),
    )
    return plume
