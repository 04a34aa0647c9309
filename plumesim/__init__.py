"""plumesim: a MuJoCo REMUS 100 AUV that traces a turbulent chemical plume to its source.

The library, one subpackage per layer, imports pointing down only: ``fields`` (current,
Lagrangian plume), ``vehicle`` (the MJCF model, its hydrodynamics, the sensors), ``gnc``
(guidance and autopilots), ``planner`` (the moth-inspired strategies), ``mission`` (scenarios,
the policy, one mission), ``render`` (off-screen frames and videos) and ``evaluation`` (Monte Carlo
batches, statistics, reports); the shared validation helpers are in ``plumesim.validation``. The
dm_control domain lives in the sibling package ``tasks``.
"""

__version__ = "0.1.0"
