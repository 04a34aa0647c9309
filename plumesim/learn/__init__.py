"""Learning agents on the benchmark: the point vehicle's environment, a learner's features, the evaluation.

- :class:`~plumesim.learn.env.KinematicPlumeEnv`: a scenario's mission with the kinematic harness's
  point vehicle, steered by a heading relative to up-flow of the prior f_dir, or declaring; the
  ``tasks`` observations and rewards (extra ``gym``).
- :class:`~plumesim.learn.features.PlumeFeatures`: those observations as one vector in the plume
  frame, with a memory of the plume met so far.
- :func:`~plumesim.learn.agent.learner_env` and :func:`~plumesim.learn.agent.evaluate_agent`: the
  agent's environment, and its evaluation on a task's seeds in the results format of ``plumesim mc``.
- :mod:`plumesim.learn.sb3`: Stable-Baselines3 on Gymnasium's vector environments (extra ``learn``).

The training example is examples/learn_ppo.py (docs/guide/learning.md).
"""

from plumesim.learn.agent import AGENT_VEHICLE, agent_runner, evaluate_agent, fly_agent, learner_env
from plumesim.learn.env import LEARNER_REWARDS, OBSERVATION_KEYS, KinematicPlumeEnv
from plumesim.learn.features import FEATURES, PlumeFeatures

__all__ = [
    "AGENT_VEHICLE",
    "FEATURES",
    "LEARNER_REWARDS",
    "OBSERVATION_KEYS",
    "KinematicPlumeEnv",
    "PlumeFeatures",
    "agent_runner",
    "evaluate_agent",
    "fly_agent",
    "learner_env",
]
