"""Configuration of mission rendering: what a frame shows (RenderConfig) and how a video is written (VideoConfig).

Frozen, keyword-only dataclasses validated when built (plumesim.validation).
"""

from __future__ import annotations

from plumesim.validation import (
    ConfigError,
    check_bool,
    check_choice,
    check_int,
    check_interval,
    check_nonnegative,
    check_positive,
    check_range,
    config,
    field_name,
)

__all__ = ["RenderConfig", "VideoConfig", "RENDER_VIEWS", "PARTICLE_COLOURINGS"]

# ---------------------------------------------------------------------------------------
# Rendering: mission videos (plumesim/render.py, plumesim/video.py)
# ---------------------------------------------------------------------------------------


RENDER_VIEWS = ("composite", "overview", "chase", "topdown")
"""The views a mission video can show: the three MJCF cameras, or all three side by side."""
PARTICLE_COLOURINGS = ("concentration", "age")


@config
class RenderConfig:
    """What a mission frame shows and how: size, view, plume particles, trail, markers, HUD.

    The sizes are per view because one world size cannot suit both: the overview shows 500 m in
    a few hundred pixels (a particle must be about a metre to cover two pixels), the chase camera
    a few metres around the vehicle (a metre-wide particle would hide it).
    """

    width_px: int = 1280
    """Frame width (px); even, for H.264's 4:2:0 chroma."""
    height_px: int = 720
    """Frame height (px); even. The composite puts the square overview (height x height) on the
    left and the chase (top) and top-down (bottom) views in the column to its right."""
    view: str = "composite"
    """One of RENDER_VIEWS."""
    draw_plume: bool = True
    """Draw the plume's particles (off: the scene without them, e.g. to see what they add)."""
    max_particles_overview: int = 5000
    """Particles drawn in the overview, a fixed random subsample of the whole plume (count)."""
    max_particles_local: int = 3000
    """Particles drawn in each following view (chase, top-down), from those within
    ``local_radius_m`` of the vehicle (count)."""
    local_radius_m: float = 45.0
    """Radius around the vehicle from which the following views draw their particles (m)."""
    particle_colour_by: str = "concentration"
    """'concentration': the tracer concentration a chemical sensor would read at the particle (the
    scenario's sensing radius), on the HUD bars' log scale, so colour means reading; 'age': time
    since release, over ``age_range_s``."""
    colour_range_gpm3: tuple[float, float] = (1e-4, 0.3)
    """Log colour scale of concentrations, shared by the particles and the HUD sensor bars
    (g/m^3): in the straight plume one particle in a 2 m sensing sphere reads 3e-4, the core near
    the source about 0.3."""
    age_range_s: tuple[float, float] = (0.0, 1200.0)
    """Colour scale of particle ages for ``particle_colour_by='age'`` (s)."""
    particle_radius_overview_m: float = 0.9
    """Particle radius in the overview (m): about two pixels at 720 px over the 530 m view."""
    particle_radius_topdown_m: float = 0.22
    """Particle radius in the top-down follow view (m)."""
    particle_radius_chase_m: float = 0.05
    """Particle radius in the chase view (m); the vehicle is 0.19 m across."""
    particle_alpha: float = 1.0
    """Particle opacity in (0, 1]; below 1 the particles read as a cloud, and a software renderer
    takes about 30 % longer (MuJoCo sorts and blends transparent geoms)."""
    trail_spacing_m: float = 1.0
    """A trail point is kept every this many metres travelled (m)."""
    trail_max_points: int = 3000
    """Most trail points kept; past it every other point is dropped, so the whole mission stays drawn."""
    detection_spacing_m: float = 2.0
    """A detection marker is kept every this many metres along the path while detecting (m)."""
    max_detections: int = 1500
    """Most detection markers kept (count); past it every other one is dropped."""
    msaa_samples: int | None = None
    """Multisample anti-aliasing samples of the off-screen buffer; None: 4 on a GPU, 0 on a
    software renderer (llvmpipe takes about three times as long per frame with 4)."""
    sphere_slices: int = 8
    """Slices (and half as many stacks, at least 4) of MuJoCo's built-in sphere mesh: the
    model's 28 x 16 costs a software renderer most of its time once thousands of particles are
    drawn, and particles a few pixels wide show no facets at 8."""
    fog: bool = True
    """Underwater fog in the chase view (from 30 m to 150 m)."""
    hud: bool = True
    """Overlay the heads-up display: time, behaviour, sensor bars, CL_dir, distance to source."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            check_int(self, name, value, 16, 8192)
            if value % 2:
                raise ConfigError(field_name(self, name), value, "must be even (H.264 4:2:0 needs even frame sizes)")
        check_choice(self, "view", self.view, RENDER_VIEWS)
        if self.view == "composite" and self.width_px < self.height_px + 16:
            raise ConfigError(
                field_name(self, "width_px"),
                self.width_px,
                f"must be >= height_px + 16 = {self.height_px + 16} for the composite view",
            )
        check_int(self, "max_particles_overview", self.max_particles_overview, 0, 100_000)
        check_int(self, "max_particles_local", self.max_particles_local, 0, 100_000)
        check_positive(self, "local_radius_m", self.local_radius_m)
        check_choice(self, "particle_colour_by", self.particle_colour_by, PARTICLE_COLOURINGS)
        check_interval(self, "colour_range_gpm3", self.colour_range_gpm3)
        if not self.colour_range_gpm3[0] > 0:
            raise ConfigError(field_name(self, "colour_range_gpm3"), self.colour_range_gpm3, "must be > 0 (a log scale)")
        check_interval(self, "age_range_s", self.age_range_s)
        for name in ("particle_radius_overview_m", "particle_radius_topdown_m", "particle_radius_chase_m"):
            check_positive(self, name, getattr(self, name))
        check_range(self, "particle_alpha", self.particle_alpha, 0.0, 1.0, low_open=True)
        check_positive(self, "trail_spacing_m", self.trail_spacing_m)
        check_int(self, "trail_max_points", self.trail_max_points, 2, 100_000)
        check_positive(self, "detection_spacing_m", self.detection_spacing_m)
        check_int(self, "max_detections", self.max_detections, 2, 100_000)
        if self.msaa_samples is not None:
            check_choice(self, "msaa_samples", self.msaa_samples, (0, 2, 4, 8))
        check_int(self, "sphere_slices", self.sphere_slices, 6, 64)
        for name in ("draw_plume", "fog", "hud"):
            check_bool(self, name, getattr(self, name))


@config
class VideoConfig:
    """When frames are taken and how the video is encoded.

    Frame k shows the simulated time ``start_s + k * speedup / fps``: it is rendered after the
    first control step that reaches that time (0.1 s steps; when frames are due faster than the
    steps come, a step's frame is repeated).
    """

    fps: float = 30.0
    """Frames per second of video."""
    speedup: float = 10.0
    """Simulated seconds per second of video: 10 shows the paper's 570-1100 s straight missions in 1-2 min."""
    start_s: float = 0.0
    """Simulated time of the first frame (s)."""
    duration_s: float | None = None
    """Simulated time covered (s); None: to the end of the mission."""
    hold_end_s: float = 3.0
    """Seconds of video the last frame is held (the declaration stays readable)."""
    crf: int = 26
    """x264 constant rate factor: 0 lossless, 51 worst. The moving particles are fine detail: the
    default video of the straight mission (1280 x 720, 70 s) is 38 MB at 26, 50 MB at x264's 23."""
    preset: str = "medium"
    """x264 speed preset."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_range(self, "fps", self.fps, 1.0, 240.0)
        check_positive(self, "speedup", self.speedup)
        check_nonnegative(self, "start_s", self.start_s)
        if self.duration_s is not None:
            check_positive(self, "duration_s", self.duration_s)
        check_nonnegative(self, "hold_end_s", self.hold_end_s)
        check_int(self, "crf", self.crf, 0, 51)
        check_choice(self, "preset", self.preset, X264_PRESETS)

    @property
    def frame_interval_s(self) -> float:
        """Simulated seconds between frames."""
        return self.speedup / self.fps


X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")


# ---------------------------------------------------------------------------------------
# Missions
# ---------------------------------------------------------------------------------------
