"""The closed-form spin-up of a fresh plume in a uniform steady current (``LagrangianPlume.spin_up``).

The kernel is :func:`plumesim.fields._spinup_kernels.draw_developed`; this module says when it
applies (:func:`closed_form_obstacle`) and writes its particles into a plume (:func:`draw_closed_form`).
"""

from __future__ import annotations

import numpy as np

from plumesim.fields import _plume_kernels as K
from plumesim.fields import _spinup_kernels as S
from plumesim.fields.config import PlumeConfig

__all__ = ["SPIN_UP_SALT", "closed_form_obstacle", "draw_closed_form"]

SPIN_UP_SALT = 0x13198A2E03707344
"""Salt of the closed-form draw's random stream (apart from every move's)."""


def closed_form_obstacle(config: PlumeConfig, flow) -> str | None:
    """Why the closed-form spin-up cannot develop a plume of ``config`` in ``flow``; None when it can.

    It needs a uniform steady current (:class:`~plumesim.fields.flow.UniformFlow`), and with a
    reflecting surface and seabed no vertical drift (no buoyant rise, no vertical current).
    """
    from plumesim.fields.flow import UniformFlow

    if type(flow) is not UniformFlow:
        return f"needs a uniform steady current (UniformFlow), not {type(flow).__name__}"
    if config.vertical_boundary == "reflect" and (config.buoyancy_flux_m4ps3 > 0 or flow.velocity[2] != 0):
        return "has no closed form for vertical_boundary='reflect' with a vertical drift (a buoyant rise or a vertical current)"
    return None


def draw_closed_form(plume, duration: float, monitor_dt: float) -> bool:
    """Draw ``plume``'s developed particles (``LagrangianPlume.spin_up``); False (and nothing changed) if they would outgrow the cap."""
    cfg = plume.config
    total = plume._remainder + cfg.release_rate * duration
    count = int(total + 1e-9)
    reflect = cfg.vertical_boundary == "reflect"
    velocity = np.array(plume.flow.velocity, dtype=float)
    key = K.step_key(plume._key, 0, SPIN_UP_SALT)
    n = S.draw_developed(
        plume._pos,
        plume._age,
        plume._cell,
        count,
        float(duration),
        plume._source,
        0.5 * cfg.source_diameter,
        velocity,
        plume._diffusivity,
        plume._box,
        cfg.max_age,
        plume._rise,
        reflect,
        float(monitor_dt),
        key,
        plume._inv_h,
    )
    if n > cfg.max_particles:
        return False
    plume._n = n
    plume._remainder = max(total - count, 0.0)
    plume.flow.step(t=plume.time, dt=duration)
    plume.time += duration
    plume.ages_time_s = plume.time
    plume._hash_valid = False
    return True
