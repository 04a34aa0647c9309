"""``infotaxis``: Bayesian source estimation and information-seeking legs, with the two chemical sensors only.

The strategy keeps a posterior over where the source is and which way its plume develops
(:class:`~plumesim.planner.infotaxis.belief.ParticleBelief`), updates it with every detection and
every non-detection through a plume model of its own config
(:mod:`plumesim.planner.infotaxis.model`), flies the leg that it expects to teach it most per
second (:mod:`plumesim.planner.infotaxis.moves`: infotaxis after Vergassola, Villermaux and
Shraiman 2007, or space-aware infotaxis after Loisy and Eloy 2022), and declares when the
posterior is concentrated, with the radius that holds a stated share of it
(:mod:`plumesim.planner.infotaxis.planner`).
"""

from __future__ import annotations

from plumesim.planner.infotaxis.config import SCORES, InfotaxisConfig
from plumesim.planner.infotaxis.planner import INFOTAXIS_TRANSITIONS, InfotaxisPlanner

__all__ = ["InfotaxisConfig", "InfotaxisPlanner", "INFOTAXIS_TRANSITIONS", "SCORES"]
