"""A learner's view of the observations: one float32 vector in the plume frame, with a memory of the plume.

:class:`PlumeFeatures` wraps any environment whose observations have the ``tasks`` keys
(:class:`~plumesim.learn.env.KinematicPlumeEnv`, ``plumesim.gym.PlumeTracingGym``) and gives a
policy :data:`FEATURES`, computed from the observations alone (nothing of the true source, the
plume or the flow sensor): the vehicle's heading and its position from its start in the frame of
the brief's prior f_dir (section III.A), where it is in the area, its two sensors' readings, and
what it has met of the plume so far, as a planner keeps it (the last detection and the detection
farthest up the prior flow, relative to the vehicle, and the time since the last). The memory makes
a feed-forward policy able to cast back to a plume it has lost, which a single observation cannot
tell it; frame stacking (``gymnasium.wrappers.FrameStackObservation``) adds the short-term trend.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # the extra is not installed
    raise ImportError(f"plumesim.learn needs gymnasium: pip install 'plumesim[gym]' ({exc})") from exc

__all__ = ["FEATURES", "PlumeFeatures", "LENGTH_SCALE_M", "CHEM_SCALE_GPM3", "TIME_SCALE_S", "LOST_SCALE_S"]

LENGTH_SCALE_M = 100.0
"""Positions are given in units of this length (m)."""
CHEM_SCALE_GPM3 = 1e-3
"""Readings are given as ``log1p(c / CHEM_SCALE_GPM3)``: the scenarios' detection threshold (g/m^3)."""
TIME_SCALE_S = 1000.0
"""The mission time is given in units of this (s)."""
LOST_SCALE_S = 60.0
"""The time since the last detection is given in units of this (s), at most :data:`LOST_CAP` of them."""
LOST_CAP = 10.0

FEATURES = (
    "heading_cos", "heading_sin",  # heading from up-flow of the prior (cos, sin)
    "start_up", "start_left",  # position from the start: up the prior flow, to its left (LENGTH_SCALE_M)
    "area_u", "area_v",  # position in the area's own frame, -1 to 1 across it
    "chem_left", "chem_right",  # each sensor's highest reading of the decision period, log1p(c / CHEM_SCALE_GPM3)
    "detected_left", "detected_right",  # the share of the period's samples above the threshold
    "detected_ever",  # 1 once the plume has been detected this episode
    "time_lost",  # time since the last detection (LOST_SCALE_S, LOST_CAP when never)
    "last_up", "last_left",  # the last detection from the vehicle: up the prior flow, to its left
    "upmost_up", "upmost_left",  # the detection farthest up the prior flow, from the vehicle
    "time",  # mission time (TIME_SCALE_S)
)  # fmt: skip
"""The feature vector's entries, in order."""


class PlumeFeatures(gymnasium.Wrapper):
    """Observations as :data:`FEATURES` (a float32 ``Box``), with the episode's memory of the plume.

    Args:
        env: an environment with the ``tasks`` observation keys; ``chem_max`` and ``detected_fraction``
            where it has them (:class:`~plumesim.learn.env.KinematicPlumeEnv`), else the reading of the step.

    Raises:
        TypeError: ``env``'s observations lack a key of the tasks'.
    """

    def __init__(self, env: gymnasium.Env):
        super().__init__(env)
        keys = set(getattr(env.observation_space, "spaces", {}))
        missing = {"position", "heading", "time", "chem_left", "chem_right", "chem_detected", "area", "flow_dir_prior"} - keys
        if missing:
            raise TypeError(f"env = {env!r}: its observations lack {', '.join(sorted(missing))} (the tasks keys)")
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(FEATURES),), dtype=np.float32)
        self._start = None

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._start = (float(obs["position"][0]), float(obs["position"][1]))
        self._last = self._upmost = None
        self._last_time = None
        return self.features(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.features(obs), reward, terminated, truncated, info

    def features(self, obs) -> np.ndarray:
        """The feature vector of an observation, updating the memory of the plume with it.

        Args:
            obs: the wrapped environment's observation.

        Returns:
            A float32 vector of :data:`FEATURES`.
        """
        x, y = float(obs["position"][0]), float(obs["position"][1])
        t = float(obs["time"][0])
        up = float(obs["flow_dir_prior"][0]) + math.pi
        cu, su = math.cos(up), math.sin(up)

        def in_frame(dx, dy):  # a world vector as (up the prior flow, to its left), scaled
            return ((dx * cu + dy * su) / LENGTH_SCALE_M, (-dx * su + dy * cu) / LENGTH_SCALE_M)

        if "chem_max" in obs:
            chem, detected = obs["chem_max"], obs["detected_fraction"]
        else:
            chem = (float(obs["chem_left"][0]), float(obs["chem_right"][0]))
            detected = obs["chem_detected"]
        if detected[0] > 0 or detected[1] > 0:
            self._last, self._last_time = (x, y), t
            if self._upmost is None or in_frame(x - self._upmost[0], y - self._upmost[1])[0] > 0:
                self._upmost = (x, y)
        x0, x1, y0, y1, turn = (float(v) for v in obs["area"])
        c, s = math.cos(turn), math.sin(turn)
        ax, ay = x * c + y * s, -x * s + y * c  # the position in the area's own frame
        heading = float(obs["heading"][0]) - up
        never = self._last is None
        out = [
            math.cos(heading),
            math.sin(heading),
            *in_frame(x - self._start[0], y - self._start[1]),
            2.0 * (ax - x0) / (x1 - x0) - 1.0,
            2.0 * (ay - y0) / (y1 - y0) - 1.0,
            math.log1p(max(float(chem[0]), 0.0) / CHEM_SCALE_GPM3),
            math.log1p(max(float(chem[1]), 0.0) / CHEM_SCALE_GPM3),
            float(detected[0]),
            float(detected[1]),
            0.0 if never else 1.0,
            LOST_CAP if never else min((t - self._last_time) / LOST_SCALE_S, LOST_CAP),
            *((0.0, 0.0) if never else in_frame(self._last[0] - x, self._last[1] - y)),
            *((0.0, 0.0) if never else in_frame(self._upmost[0] - x, self._upmost[1] - y)),
            t / TIME_SCALE_S,
        ]
        return np.asarray(out, dtype=np.float32)
