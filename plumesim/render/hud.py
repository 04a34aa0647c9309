"""The heads-up display of a mission video, drawn with Pillow over the rendered frame.

It shows what a viewer needs to follow the planner: the simulated time and the speed-up, the
active behaviour (in its trail colour, plumesim.mission.log.BEHAVIOUR_COLOURS) and Track-In's
sub-behaviour, the two chemical sensors' readings as log-scale bars with the detection
threshold, the estimated centreline direction CL_dir (eq. 4), the distance to the true source,
the particles' colour scale (the bars' scale), the behaviour colour key, the view names, and
the declaration once it is made. Panels are darkened with NumPy and text drawn opaque: no
alpha compositing of whole frames.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from matplotlib import font_manager
from matplotlib.colors import to_rgb
from PIL import Image, ImageDraw, ImageFont

from plumesim.mission.log import BEHAVIOUR_COLOURS
from plumesim.render.scene import colour_lut, log_fraction

__all__ = ["HudState", "Panel", "draw_hud", "BEHAVIOUR_LABELS"]

BEHAVIOUR_LABELS = {
    "find_plume": "Find-Plume",
    "track_in": "Track-In",
    "track_out": "Track-Out (plume lost)",
    "reacquire": "Reacquire",
    "declare_source": "Declare-Source",
    "return": "Return (source declared)",
    "infotaxis": "Infotaxis (legs on the belief)",
}
SUB_BEHAVIOUR_LABELS = {"mapping": "mapping the plume", "right": "to the right", "left": "to the left"}
VIEW_LABELS = {"overview": "overview (fixed, whole area)", "chase": "chase", "topdown": "top-down, following"}
SENSOR_RGB = {"left": (235, 60, 60), "right": (60, 210, 90)}
"""The colours of the chem_left (port, red) and chem_right (starboard, green) sensor spheres of the MJCF."""


@dataclasses.dataclass(frozen=True)
class Panel:
    """One view's rectangle in the frame (px)."""

    view: str
    x: int
    y: int
    width: int
    height: int


@dataclasses.dataclass(frozen=True)
class HudState:
    """What the HUD shows for one frame."""

    time_s: float
    speedup: float
    behaviour: str | None
    sub_behaviour: str | None
    c_left: float
    c_right: float
    detect_left: bool
    detect_right: bool
    threshold_gpm3: float
    cl_dir_deg: float | None
    distance_to_source_m: float
    title: str = ""
    declared_xy: tuple[float, float] | None = None
    declared_error_m: float | None = None
    declared_success: bool | None = None


@functools.cache
def _font(size: int, bold: bool = False) -> ImageFont.FreeTypeFont:
    path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans", weight="bold" if bold else "normal"))
    return ImageFont.truetype(path, size)


def _rgb255(colour) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in to_rgb(colour))


def _shade(frame: np.ndarray, box, factor: float = 0.35) -> None:
    """Darken ``frame`` inside ``box`` (x0, y0, x1, y1), clipped to the frame: the text's backing."""
    h, w = frame.shape[:2]
    x0, y0, x1, y1 = (int(v) for v in box)
    x0, x1 = max(0, x0), min(w, x1)
    y0, y1 = max(0, y0), min(h, y1)
    if x1 > x0 and y1 > y0:
        region = frame[y0:y1, x0:x1]
        region[:] = (region.astype(np.uint16) * int(factor * 256) >> 8).astype(np.uint8)


def _reading_text(value: float) -> str:
    return "0" if value <= 0 else f"{value:.1e}"


def draw_hud(
    frame: np.ndarray,
    panels: list[Panel],
    state: HudState,
    colour_range_gpm3: tuple[float, float],
    colour_by: str = "concentration",
    age_range_s=(0.0, 1200.0),
) -> np.ndarray:
    """Draw the HUD onto ``frame`` (H, W, 3) uint8 in place, and return it."""
    h = frame.shape[0]
    s = max(0.5, h / 720.0)  # everything scales with the frame height
    pad = int(8 * s)
    big, mid, small = _font(int(20 * s), True), _font(int(15 * s)), _font(int(12 * s))
    main = next((p for p in panels if p.view == "overview"), panels[0])

    # Backings first (NumPy), then all text and bars in one Pillow pass.
    info_box = (main.x + pad, main.y + pad, main.x + pad + int(330 * s), main.y + pad + int(178 * s))
    _shade(frame, info_box)
    legend_h = int(62 * s)
    legend_box = (main.x + pad, main.y + main.height - pad - legend_h, main.x + main.width - pad, main.y + main.height - pad)
    _shade(frame, legend_box)
    for p in panels:
        label = VIEW_LABELS.get(p.view, p.view)
        if p is not main:
            _shade(frame, (p.x + pad, p.y + pad, p.x + pad + int(8 * s) + int(small.getlength(label)), p.y + pad + int(20 * s)))
    banner = None
    if state.declared_xy is not None:
        outcome = "" if state.declared_success is None else (": success" if state.declared_success else ": failure")
        err = "" if state.declared_error_m is None else f", error {state.declared_error_m:.1f} m"
        banner = f"SOURCE DECLARED at ({state.declared_xy[0]:.1f}, {state.declared_xy[1]:.1f}) m{err}{outcome}"
        bw = int(mid.getlength(banner)) + 2 * pad
        bx = main.x + (main.width - bw) // 2
        by = main.y + int(196 * s)
        _shade(frame, (bx, by, bx + bw, by + int(28 * s)), 0.25)

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    x, y = info_box[0] + pad, info_box[1] + pad // 2
    draw.text((x, y), f"t = {state.time_s:7.1f} s", font=big, fill=(255, 255, 255))
    draw.text((x + int(190 * s), y + int(4 * s)), f"{state.speedup:g}x real time", font=small, fill=(200, 200, 200))
    y += int(28 * s)
    name = state.behaviour or "starting"
    colour = _rgb255(BEHAVIOUR_COLOURS.get(name, "white"))
    draw.rectangle((x, y + int(3 * s), x + int(12 * s), y + int(15 * s)), fill=colour)
    label = BEHAVIOUR_LABELS.get(name, name)
    if state.sub_behaviour:
        label += f": {SUB_BEHAVIOUR_LABELS.get(state.sub_behaviour, state.sub_behaviour)}"
    draw.text((x + int(18 * s), y), label, font=mid, fill=_brighten(colour))
    y += int(24 * s)
    cl = "no estimate yet" if state.cl_dir_deg is None else f"{state.cl_dir_deg % 360.0:6.1f} deg"
    draw.text((x, y), f"CL_dir (eq. 4): {cl}", font=mid, fill=(120, 240, 255))
    y += int(22 * s)
    draw.text((x, y), f"distance to source: {state.distance_to_source_m:6.1f} m", font=mid, fill=(255, 220, 80))
    y += int(26 * s)
    lo, hi = colour_range_gpm3
    bar_x, bar_w, bar_h = x + int(70 * s), int(170 * s), int(12 * s)
    for side, value, hit in (("left", state.c_left, state.detect_left), ("right", state.c_right, state.detect_right)):
        tag = "S_L port" if side == "left" else "S_R stbd"
        draw.text((x, y - int(2 * s)), tag, font=small, fill=SENSOR_RGB[side])
        frac = float(log_fraction(np.array([value]), lo, hi)[0]) if value > 0 else 0.0
        draw.rectangle((bar_x, y, bar_x + bar_w, y + bar_h), outline=(160, 160, 160), fill=(25, 25, 25))
        if frac > 0:
            fill = SENSOR_RGB[side] if hit else (110, 110, 110)
            draw.rectangle((bar_x + 1, y + 1, bar_x + 1 + int(frac * (bar_w - 2)), y + bar_h - 1), fill=fill)
        if state.threshold_gpm3 > 0:
            tx = bar_x + int(float(log_fraction(np.array([state.threshold_gpm3]), lo, hi)[0]) * bar_w)
            draw.line((tx, y - int(3 * s), tx, y + bar_h + int(3 * s)), fill=(255, 255, 255), width=max(1, int(2 * s)))
        draw.text((bar_x + bar_w + int(6 * s), y - int(2 * s)), _reading_text(value), font=small, fill=(230, 230, 230))
        y += bar_h + int(8 * s)
    draw.text((x, y - int(2 * s)), "g/m^3, log scale; | = detection threshold", font=small, fill=(170, 170, 170))

    _legend(image, draw, legend_box, s, pad, small, colour_range_gpm3, colour_by, age_range_s)
    for p in panels:
        if p is not main:
            draw.text(
                (p.x + pad + int(4 * s), p.y + pad + int(2 * s)),
                VIEW_LABELS.get(p.view, p.view),
                font=small,
                fill=(235, 235, 235),
            )
    if state.title:
        tw = int(small.getlength(state.title))
        draw.text((main.x + main.width - pad - tw, main.y + pad), state.title, font=small, fill=(235, 235, 235))
    if banner is not None:
        bw = int(mid.getlength(banner)) + 2 * pad
        draw.text((main.x + (main.width - bw) // 2 + pad, main.y + int(200 * s)), banner, font=mid, fill=(255, 90, 90))
    frame[:] = np.asarray(image)
    return frame


def _brighten(rgb) -> tuple[int, int, int]:
    """A lighter tone of a trail colour, readable as text on the darkened backing."""
    return tuple(int(c + (255 - c) * 0.35) for c in rgb)


@functools.cache
def _colour_bar(width: int, height: int) -> np.ndarray:
    lut = colour_lut()
    idx = np.linspace(0, len(lut) - 1, width).astype(int)
    return np.broadcast_to((lut[idx, :3] * 255).astype(np.uint8)[None], (height, width, 3)).copy()


def _legend(image, draw, box, s, pad, font, colour_range_gpm3, colour_by, age_range_s) -> None:
    """The behaviour colour key and the particles' colour bar, along the bottom of the main view."""
    x0, y0, x1, _ = box
    x, y = x0 + pad, y0 + pad // 2
    for name, colour in BEHAVIOUR_COLOURS.items():
        label = BEHAVIOUR_LABELS.get(name, name).split(" (")[0]
        rgb = _rgb255(colour)
        draw.line((x, y + int(8 * s), x + int(18 * s), y + int(8 * s)), fill=rgb, width=max(2, int(4 * s)))
        draw.text((x + int(22 * s), y), label, font=font, fill=_brighten(rgb))
        x += int(30 * s) + int(font.getlength(label))
        if x > x1 - int(120 * s):
            x, y = x0 + pad, y + int(16 * s)
    y = y0 + int(34 * s)
    x = x0 + pad
    lead = "plume particles:" if colour_by == "concentration" else "particle age:"
    draw.text((x, y), lead, font=font, fill=(220, 220, 220))
    bx = x + int(font.getlength(lead)) + int(8 * s)
    bw = max(10, min(int(260 * s), x1 - bx - int(150 * s)))
    bh = int(10 * s)
    image.paste(Image.fromarray(_colour_bar(bw, bh)), (bx, y + int(3 * s)))
    if colour_by == "concentration":
        lo, hi = colour_range_gpm3
        ends = (f"{lo:.0e}", f"{hi:.0e} g/m^3 (a sensor's reading there)")
    else:
        ends = (f"{age_range_s[0]:.0f} s", f"{age_range_s[1]:.0f} s since release")
    draw.text((bx - int(font.getlength(ends[0])) // 2, y + int(14 * s)), ends[0], font=font, fill=(200, 200, 200))
    draw.text((bx + bw + int(6 * s), y), ends[1], font=font, fill=(200, 200, 200))
