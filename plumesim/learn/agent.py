"""A learning agent's environment and its evaluation by the benchmark's protocol, in the batches' results format.

:func:`learner_env` is the environment an agent trains and is evaluated in: the point vehicle's
mission (:class:`~plumesim.learn.env.KinematicPlumeEnv`) seen through :class:`~plumesim.learn.features.PlumeFeatures`,
the last ``n_stack`` feature vectors stacked and flattened. :func:`evaluate_agent` flies a policy on a
task's seeds as a batch of ``plumesim mc`` does (plumesim.evaluation.batch.run_batch): one results
row per mission, keyed by its :class:`~plumesim.evaluation.batch.MissionSpec` (the agent's name as
its strategy, vehicle ``kinematic``), with the mission summary the kinematic harness writes
(plumesim.mission.log.SUMMARY_KEYS), so that ``plumesim report`` tabulates the agent beside the
planners, and an interrupted evaluation resumes where it stopped.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, Sequence

import gymnasium
from gymnasium.wrappers import FlattenObservation, FrameStackObservation

from plumesim.evaluation.batch import MissionSpec, run_batch
from plumesim.learn.env import KinematicPlumeEnv
from plumesim.learn.features import PlumeFeatures
from plumesim.validation import ConfigError, check_int

__all__ = ["learner_env", "fly_agent", "agent_runner", "evaluate_agent", "AGENT_VEHICLE"]

AGENT_VEHICLE = "kinematic"
"""The vehicle column of an agent's rows: it flies the point vehicle (``plumesim mc --vehicle kinematic``'s)."""

Policy = Callable[[Any], Any]
"""``policy(observation) -> action``; one with ``reset()`` is reset at each episode's start."""


def learner_env(task: str = "random_straight", *, n_stack: int = 4, **env_kwargs) -> gymnasium.Env:
    """The agent's environment: ``KinematicPlumeEnv(task, **env_kwargs)``, its :data:`~plumesim.learn.features.FEATURES`,
    the last ``n_stack`` of them stacked (zeros before the first) and flattened into one float32 vector.

    Args:
        task: the task's name.
        n_stack: how many feature vectors are stacked (1: none).
        **env_kwargs: passed to :class:`~plumesim.learn.env.KinematicPlumeEnv`.

    Returns:
        The wrapped environment.

    Raises:
        ConfigError: ``n_stack`` below 1.
    """
    check_int("learner_env", "n_stack", n_stack, low=1)
    env = PlumeFeatures(KinematicPlumeEnv(task, **env_kwargs))
    if n_stack > 1:
        env = FrameStackObservation(env, n_stack, padding_type="zero")
    return FlattenObservation(env)


def fly_agent(env: gymnasium.Env, policy: Policy, seed: int) -> dict:
    """Fly ``policy`` through one episode of ``env`` (a :func:`learner_env` with ``record=True``) from ``reset(seed=seed)``
    to its end.

    Args:
        env: the agent's environment, made with ``record=True``.
        policy: maps an observation to an action (its ``reset()``, where it has one, is called first).
        seed: the episode's seed.

    Returns:
        The mission summary.

    Raises:
        ValueError: the environment keeps no record.
    """
    if callable(getattr(policy, "reset", None)):
        policy.reset()
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            if "summary" not in info:
                raise ValueError("fly_agent: the environment keeps no record (make it with record=True)")
            return info["summary"]


def agent_runner(spec: MissionSpec, *, policy: Policy, n_stack: int = 4, env_kwargs: dict | None = None) -> dict:
    """One mission of the agent for a batch (``run_batch``'s runner): the spec's task and seed, the agent's name
    (``spec.strategy``) in the summary. Bind it with ``functools.partial`` (picklable with a picklable policy).

    Args:
        spec: the mission (the point vehicle, no overrides).
        policy: maps an observation to an action.
        n_stack: as :func:`learner_env`'s.
        env_kwargs: passed to the environment.

    Returns:
        The mission summary.

    Raises:
        ConfigError: a spec for another vehicle than the point vehicle, or with overrides or a scenario file.
    """
    if spec.vehicle != AGENT_VEHICLE:
        raise ConfigError("vehicle", spec.vehicle, f"an agent of plumesim.learn flies the {AGENT_VEHICLE} vehicle only")
    if spec.overrides or spec.scenario is not None:
        raise ConfigError("overrides", dict(spec.overrides), "an agent's evaluation flies the task as registered")
    env = learner_env(spec.task, n_stack=n_stack, record=True, strategy=spec.strategy, **(env_kwargs or {}))
    try:
        return fly_agent(env, policy, spec.seed)
    finally:
        env.close()


def evaluate_agent(policy: Policy, results_path, *, strategy: str, task: str = "random_straight", seeds: Sequence[int] = range(200),
                   n_stack: int = 4, env_kwargs: dict | None = None, backend: str = "serial", workers: int | None = None,
                   progress: bool = True) -> list[dict]:  # fmt: skip
    """Fly ``policy`` on ``task``'s ``seeds`` (the protocol's evaluation seeds 0-199 by default, docs/guide/random_tasks.md)
    and append one row per mission to ``results_path`` (a batch's ``results.jsonl``; missions already there are skipped).

    Args:
        policy: ``policy(features) -> action`` over :func:`learner_env`'s observations (picklable for ``backend="local"``).
        results_path: the results file.
        strategy: the agent's name in the rows (not one of the planners').
        task: a scenario name.
        seeds: the missions' seeds.
        n_stack: the stacked feature vectors, as in training.
        env_kwargs: further :class:`KinematicPlumeEnv` arguments, as in training (``decision_period_s``, ...).
        backend: ``run_batch``'s (``serial``, ``local``).
        workers: the ``local`` backend's processes.
        progress: show a progress bar.

    Returns:
        The rows of these missions.

    Raises:
        ConfigError: ``strategy`` is a planner's name (the rows would mix with its own).
    """
    from plumesim.evaluation.results import AGENT_NAME_RULE, is_agent_name
    from plumesim.planner import STRATEGIES

    if strategy in STRATEGIES:
        raise ConfigError("strategy", strategy, f"is a planner's name ({', '.join(STRATEGIES)}): give the agent its own")
    if not is_agent_name(strategy):
        raise ConfigError("strategy", strategy, f"must be an agent's name: {AGENT_NAME_RULE}")
    kwargs = dict(env_kwargs or {})
    for name in ("record", "strategy", "freeze_plume", "scenario", "time_limit_s"):
        if name in kwargs:
            raise ConfigError(f"env_kwargs.{name}", kwargs[name], "is set by the evaluation (the task's missions as they are)")
    specs = [MissionSpec(task=task, strategy=strategy, seed=int(s), vehicle=AGENT_VEHICLE) for s in seeds]
    runner = functools.partial(agent_runner, policy=policy, n_stack=n_stack, env_kwargs=kwargs)
    runner.row_fields = {"agent": True}  # every row, an error's too, says it is an agent's (plumesim.evaluation.results)
    return run_batch(specs, results_path, runner, backend=backend, workers=workers, progress=progress, reuse_plumes=False)
