"""The REMUS 100 vehicle: the MJCF builder, frames and named accessors (remus100.py), the Prestero
hydrodynamics and its kernel, the hull profile, manoeuvre trials, the MuJoCo fluid fit, the chemical
sensor pair and the navigation state. Importing the package imports only its configs (no MuJoCo).
"""

from plumesim.vehicle.config import HYDRODYNAMICS_MODELS, MujocoFluidConfig, PresteroConfig, SensorConfig, VehicleConfig

__all__ = ["HYDRODYNAMICS_MODELS", "MujocoFluidConfig", "PresteroConfig", "SensorConfig", "VehicleConfig"]
