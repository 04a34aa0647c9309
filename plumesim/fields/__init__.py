"""Environmental fields: the field protocol (``reset(rng)``, ``step(t, dt)``, ``sample(points)``),
the meandering current (flow.py), the Lagrangian plume (plume.py), their numba kernels and the
NumPy references the kernels are tested against; fields read from files (extra ``data``): gridded
fields in world metres (gridded.py), ocean-model currents on longitude / latitude (ocean.py, with
geodesy.py's projection) and recorded plume movies (movie.py). Importing the package imports only its configs.
"""

from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig

__all__ = ["MeanderingFlowConfig", "PlumeConfig"]
