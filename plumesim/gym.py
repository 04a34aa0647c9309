"""Gymnasium adapter of the plume-tracing tasks (extra ``gym``: ``pip install plumesim[gym]``).

``import plumesim.gym`` registers one Gymnasium id per task of the ``tasks`` domain:
``plumesim/Straight-v0``, ``plumesim/Meander-v0``, ``plumesim/Dynamic-v0`` and
``plumesim/DynamicStrong-v0`` (:data:`GYM_IDS`); ``gymnasium.make(id, render_mode="rgb_array",
**task_kwargs)`` builds ``tasks.load(name, **task_kwargs)`` and wraps it in :class:`PlumeTracingGym`.

    import gymnasium as gym
    import plumesim.gym
    env = gym.make("plumesim/Straight-v0", render_mode="rgb_array", time_limit=600.0)
    obs, info = env.reset(seed=3)          # exactly the first episode of tasks.load("straight", seed=3)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    frame = env.render()                   # (H, W, 3) uint8: the mission frame, plume particles included

- Spaces come from the dm_env specs: a ``Dict`` of unbounded float64 ``Box`` observations (the
  keys of ``tasks/plume_tracing.py``), and the ``Box`` action of the six channels (propeller,
  rudder, stern planes in [-1, 1], the declaration flag in [0, 1], the declared x, y within the area).
- ``terminated`` on a declaration (``info["end_reason"] == "declared"``); ``truncated`` at the time
  limit (``end_reason`` ``'time_limit'``) and when the task truncates (``'left_area'``, the detail in
  ``info["end_detail"]``). Stepping an ended episode raises: call ``reset``.
- ``reset(seed=s)`` makes the episode the first of ``tasks.load(task, seed=s)`` (plume, current,
  sensor noise: the task's own episode seeding, ``PlumeTracing.reseed``; a generic dm_control
  wrapper would reseed ``task.random``, which these tasks do not read). ``reset()`` without a seed
  goes on to the environment's next episode (``[s, 1]``, ``[s, 2]``, ...), deterministically.
- ``render()`` (``render_mode="rgb_array"``) draws the frame of ``plumesim.render.MissionRenderer``
  at ``render_config``'s size (default 640 x 360, the composite view; off-screen, ``MUJOCO_GL=egl``),
  with the HUD unless ``RenderConfig(hud=False)`` (below about 480 px wide the HUD covers the frame).

The layering of the project holds (plumesim never imports ``tasks``): the ids point at the entry
point ``tasks:make_gym``, which Gymnasium imports when an id is made; :class:`PlumeTracingGym`
itself wraps any environment of the domain it is given.

A dm_env policy (``plumesim.mission.policy.PlannerPolicy``) flies through the adapter with
:func:`dm_time_step`: ``action = policy(dm_time_step(obs, first))``.
"""

from __future__ import annotations

import dm_env
import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # the extra is not installed
    raise ImportError(f"plumesim.gym needs gymnasium: pip install 'plumesim[gym]' ({exc})") from exc

from plumesim.mission.registry import SCENARIOS
from plumesim.render import RenderConfig
from plumesim.render.backend import select_backend
from plumesim.validation import SEED_MAX, check_seed

# Frames are off-screen: MUJOCO_GL=egl unless the user chose a backend (effective when this module is
# imported before MuJoCo, as ``import plumesim.gym`` before ``gymnasium.make`` is).
select_backend()

__all__ = ["GYM_IDS", "PlumeTracingGym", "dm_time_step", "gym_id", "observation_space", "action_space"]

RENDER_MODES = ("rgb_array",)


def gym_id(task_name: str) -> str:
    """The Gymnasium id of a task: ``'dynamic_strong'`` -> ``'plumesim/DynamicStrong-v0'``."""
    return "plumesim/" + "".join(part.capitalize() for part in task_name.split("_")) + "-v0"


GYM_IDS: dict[str, str] = {gym_id(name): name for name in SCENARIOS}
"""Gymnasium id -> task name, one per task of the ``tasks`` domain (its tasks are the scenarios)."""


def check_render_mode(render_mode) -> None:
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode = {render_mode!r}: must be None or one of {', '.join(map(repr, RENDER_MODES))}")


def observation_space(spec: dict) -> spaces.Dict:
    """The Gymnasium space of a dm_env observation spec (a mapping of ``specs.Array``)."""
    out = {}
    for name, s in spec.items():
        if isinstance(s, dm_env.specs.BoundedArray):
            out[name] = action_space(s)
        else:
            out[name] = spaces.Box(low=-np.inf, high=np.inf, shape=s.shape, dtype=s.dtype)
    return spaces.Dict(out)


def action_space(spec) -> spaces.Box:
    """The Gymnasium ``Box`` of a dm_env ``BoundedArray`` action spec."""
    low = np.broadcast_to(np.asarray(spec.minimum, dtype=spec.dtype), spec.shape).copy()
    high = np.broadcast_to(np.asarray(spec.maximum, dtype=spec.dtype), spec.shape).copy()
    return spaces.Box(low=low, high=high, shape=spec.shape, dtype=spec.dtype)


def dm_time_step(observation, first: bool = False) -> dm_env.TimeStep:
    """A dm_env time step holding a Gymnasium observation, for a policy written for dm_env
    (``PlannerPolicy``): FIRST after a reset (the policy forgets its last mission), MID otherwise."""
    if first:
        return dm_env.restart(observation)
    return dm_env.TimeStep(dm_env.StepType.MID, 0.0, 1.0, observation)


class PlumeTracingGym(gymnasium.Env):
    """A ``tasks`` environment (``tasks.load(...)``) as a Gymnasium ``Env`` (see the module docstring).

    Args:
        env: a dm_control environment of the ``tasks`` domain.
        render_mode: None or ``'rgb_array'``.
        render_config: the frames' size and view (a :class:`plumesim.render.RenderConfig`).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(self, env, render_mode: str | None = None, render_config: RenderConfig | None = None):
        check_render_mode(render_mode)
        if render_config is not None and not isinstance(render_config, RenderConfig):
            raise TypeError(f"render_config = {render_config!r}: must be a plumesim.render.RenderConfig (or None)")
        task = getattr(env, "task", None)
        if not callable(getattr(task, "reseed", None)):
            raise TypeError(f"env = {env!r}: must be an environment of the tasks domain (tasks.load(...))")
        self.dm_env = env
        self.render_mode = render_mode
        self.render_config = render_config if render_config is not None else RenderConfig(width_px=640, height_px=360)
        self.observation_space = observation_space(env.observation_spec())
        self.action_space = action_space(env.action_spec())
        self._time_step: dm_env.TimeStep | None = None
        self._renderer = None
        self._trace = None

    @property
    def task(self):
        return self.dm_env.task

    @property
    def physics(self):
        return self.dm_env.physics

    @property
    def time_step(self) -> dm_env.TimeStep | None:
        """The last dm_env time step (None before the first reset)."""
        return self._time_step

    def _info(self) -> dict:
        task = self.task
        return {
            "time_s": round(float(self.physics.data.time), 6),  # as the observation's time
            "end_reason": task.end_reason,
            "end_detail": task.end_detail,
            "declared_xy": task.declared_xy,
            "success": task.success,
            "seed": task.seed,
        }

    @staticmethod
    def _obs(time_step) -> dict:
        return {name: np.array(value, dtype=np.float64) for name, value in time_step.observation.items()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if options:  # refused before anything changes: the next valid reset is as if this one had not been
            raise ValueError(f"options = {options!r}: this environment takes no reset options")
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
                raise TypeError(f"seed = {seed!r}: must be an integer in [0, {SEED_MAX}] (or None)")
            check_seed("reset", "seed", seed)
        super().reset(seed=None if seed is None else int(seed))
        if seed is not None:
            self.task.reseed(seed)
        self._time_step = self.dm_env.reset()
        if self._trace is not None:
            self._trace = self._new_trace()
        self._record()
        return self._obs(self._time_step), self._info()

    def step(self, action):
        if self._time_step is None or self._time_step.last():
            raise RuntimeError("step() after the episode ended (or before the first reset): call reset()")
        self._time_step = ts = self.dm_env.step(np.asarray(action, dtype=np.float64))
        self._record()
        terminated = bool(ts.last() and self.task.end_reason == "declared")
        truncated = bool(ts.last() and not terminated)
        return self._obs(ts), float(ts.reward), terminated, truncated, self._info()

    # ---------------------------------------------------------------------- rendering
    def _new_trace(self):
        from plumesim.render.scene import MissionTrace

        return MissionTrace(self.render_config)

    def _record(self) -> None:
        if self._trace is None:
            return
        obs = self._time_step.observation
        self._trace.record(obs["position"], float(obs["heading"][0]), None, bool(np.any(obs["chem_detected"] > 0.5)))

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode: make the environment with render_mode='rgb_array'")
            return None
        if self._time_step is None:
            raise RuntimeError("render() before the first reset(): call reset()")
        if self._renderer is None:
            from plumesim.render.renderer import MissionRenderer

            self._renderer = MissionRenderer(self.dm_env, self.render_config)
            self._trace = self._new_trace()
            self._record()
        from plumesim.render.renderer import hud_state

        hud = hud_state(self.dm_env, self._time_step, None, speedup=1.0, title=self.task.scenario.name)
        return self._renderer.render(self.dm_env, None, self._trace, hud=hud)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()


def _register() -> None:
    for gid, name in GYM_IDS.items():
        if gid not in gymnasium.registry:
            # gymnasium's passive checker breaks for good after a refused first reset (it marks the reset
            # checked before it ran); the adapter passes gymnasium's check_env (tests), so make() goes without it.
            gymnasium.register(id=gid, entry_point="tasks:make_gym", kwargs={"task_name": name}, disable_env_checker=True)


_register()
