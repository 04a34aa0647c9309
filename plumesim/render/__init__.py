"""Off-screen rendering: the backend choice (backend.py), scene decoration (scene.py, geoms.py), the
HUD (hud.py), the renderer (renderer.py) and video writing (video.py).

Importing this package imports only its configs, never MuJoCo: ``MUJOCO_GL`` is read when MuJoCo is
first imported, so a script chooses the backend (``plumesim.render.backend.select_backend``) first.
"""

from plumesim.render.config import PARTICLE_COLOURINGS, RENDER_VIEWS, RenderConfig, VideoConfig

__all__ = ["PARTICLE_COLOURINGS", "RENDER_VIEWS", "RenderConfig", "VideoConfig"]
