"""Guidance, navigation and control: line-of-sight guidance on lines and polygons (guidance.py) and the
speed, heading and depth autopilots (control.py). The navigation state they read is the vehicle's
(plumesim.vehicle.state.NavState). Importing the package imports only its configs.
"""

from plumesim.gnc.config import AutopilotConfig, GuidanceConfig

__all__ = ["AutopilotConfig", "GuidanceConfig"]
