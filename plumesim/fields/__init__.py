"""Environmental fields: the field protocol (``reset(rng)``, ``step(t, dt)``, ``sample(points)``),
the meandering current (flow.py), the Lagrangian plume (plume.py), their numba kernels and the
NumPy references the kernels are tested against. Importing the package imports only its configs.
"""

from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig

__all__ = ["MeanderingFlowConfig", "PlumeConfig"]
