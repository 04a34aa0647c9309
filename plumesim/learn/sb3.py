"""Stable-Baselines3 on Gymnasium's vector environments, and a trained SB3 model as a picklable policy.

Stable-Baselines3 steps its own ``VecEnv``; :class:`SB3VecEnv` presents a Gymnasium
``gymnasium.vector.VectorEnv`` (``SyncVectorEnv``, or ``AsyncVectorEnv`` with one process per
environment) as one, so that a learner trains on the vector environments any other library would
use. The vector environment must reset an ended episode in the same step
(``autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP``), as Stable-Baselines3 expects: the
ended episode's last observation and info then reach it as ``info["terminal_observation"]`` and the
info of that step. Needs the extra ``learn`` (``pip install 'plumesim[gym,learn]'``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from gymnasium.vector import AutoresetMode, VectorEnv
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as exc:  # the extra is not installed
    raise ImportError(f"plumesim.learn.sb3 needs stable-baselines3: pip install 'plumesim[gym,learn]' ({exc})") from exc

__all__ = ["SB3VecEnv", "SB3Policy", "split_infos"]


def split_infos(infos: dict, n: int) -> list[dict]:
    """A vector environment's info (a dict of arrays, each with its ``_key`` mask) as one dict per environment."""
    out: list[dict] = [{} for _ in range(n)]
    for key, values in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get("_" + key, np.ones(n, dtype=bool))
        nested = split_infos(values, n) if isinstance(values, dict) else None
        for i in np.flatnonzero(mask):
            out[i][key] = nested[i] if nested is not None else values[i]
    return out


class SB3VecEnv(VecEnv):
    """A Gymnasium vector environment as a Stable-Baselines3 ``VecEnv`` (see the module docstring).

    Args:
        vector_env: a ``gymnasium.vector.VectorEnv`` made with ``autoreset_mode=AutoresetMode.SAME_STEP``.

    Raises:
        TypeError: ``vector_env`` is not a Gymnasium vector environment.
        ValueError: it resets ended episodes otherwise than in the same step.
    """

    def __init__(self, vector_env: VectorEnv):
        if not isinstance(vector_env, VectorEnv):
            raise TypeError(f"vector_env = {vector_env!r}: must be a gymnasium.vector.VectorEnv")
        mode = vector_env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                f"vector_env resets ended episodes in mode {mode!r}: make it with autoreset_mode=AutoresetMode.SAME_STEP"
            )
        self.vector_env = vector_env
        super().__init__(vector_env.num_envs, vector_env.single_observation_space, vector_env.single_action_space)
        self._actions = None

    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else [s for s in self._seeds]
        obs, infos = self.vector_env.reset(seed=seeds)
        self.reset_infos = split_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.vector_env.step(self._actions)
        per_env = split_infos(infos, self.num_envs)
        if "final_obs" in infos:
            final = split_infos(infos["final_info"], self.num_envs)
            for i in np.flatnonzero(infos["_final_obs"]):
                self.reset_infos[i] = per_env[i]  # the new episode's reset info
                per_env[i] = {**final[i], "terminal_observation": infos["final_obs"][i]}
        for i in range(self.num_envs):
            per_env[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, np.asarray(rewards, dtype=np.float32), np.logical_or(terminated, truncated), per_env

    def close(self) -> None:
        self.vector_env.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        values = self.vector_env.get_attr(attr_name)
        return [values[i] for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        if indices is not None and list(self._get_indices(indices)) != list(range(self.num_envs)):
            raise ValueError("set_attr of some of the environments only: a Gymnasium vector environment sets all of them")
        self.vector_env.set_attr(attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        values = self.vector_env.call(method_name, *method_args, **method_kwargs)
        return [values[i] for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]  # the wrappers live inside the vector environment


class SB3Policy:
    """A saved Stable-Baselines3 model as ``policy(observation) -> action`` (deterministic), loaded on first use.

    Picklable before and after its first call (only the path travels), so a process pool can fly it.

    Args:
        path: the model's ``.zip`` (``model.save(path)``).
        algorithm: the stable_baselines3 class that saved it (``"PPO"``).
        torch_threads: PyTorch's threads in the process that loads it (``torch.set_num_threads``; None
            leaves them): one, so that a pool's workers do not each take every core for a small network.
    """

    def __init__(self, path, algorithm: str = "PPO", torch_threads: int | None = 1):
        self.path = str(path)
        self.algorithm = algorithm
        self.torch_threads = torch_threads
        self._model = None
        self._state = None

    def __getstate__(self):
        return {**self.__dict__, "_model": None, "_state": None}

    def _load(self):
        import stable_baselines3
        import torch

        if self.torch_threads is not None:
            torch.set_num_threads(self.torch_threads)

        cls = getattr(stable_baselines3, self.algorithm, None)
        if cls is None:
            raise ValueError(f"algorithm = {self.algorithm!r}: not an algorithm of stable_baselines3 (PPO, A2C, SAC, ...)")
        return cls.load(self.path, device="cpu")

    def reset(self) -> None:
        """Forget the last episode (the state of a policy that keeps one)."""
        self._state = None
        self._start = True

    def __call__(self, observation) -> np.ndarray:
        if self._model is None:
            self._model = self._load()
            self.reset()
        start = np.array([getattr(self, "_start", True)])
        action, self._state = self._model.predict(observation, state=self._state, episode_start=start, deterministic=True)
        self._start = False
        return action
