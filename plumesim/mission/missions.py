"""One plume-tracing mission in the dm_control environment, its record and its outputs.

:func:`run_mission` flies a policy (``plumesim.mission.policy.PlannerPolicy``) through an environment of
the ``tasks`` domain until the declaration or the time limit, recording every control step in
a :class:`~plumesim.mission.log.MissionRecorder` (the same recorder as the kinematic harness,
so both give the same summary). The environment is an argument: plumesim never imports
``tasks`` (docs/design.md, "Layers"); ``scripts/run_mission.py`` builds it with ``tasks.load``. Its files and
figures are written by :func:`plumesim.evaluation.outputs.write_mission_outputs`.
:func:`flight` is the same mission as a generator, one control step per ``next``, and
:func:`fly_together` flies several in turn (a batch's missions that share one plume in lockstep).
"""

from __future__ import annotations

import time
from typing import Callable

from plumesim.mission.log import MissionRecorder

__all__ = ["run_mission", "flight", "drive", "fly_together", "Stopwatch"]

StepObserver = Callable[[object, object, object], None]
"""``on_step(env, time_step, policy)``, called after every control step (rendering hooks in here)."""


def run_mission(env, policy, *, task: str, strategy: str, seed: int | None, on_step: StepObserver | None = None):
    """Fly a policy in an environment from its reset to the end of the episode.

    The episode ends at the declaration, at the time limit or when the vehicle leaves the area.
    The summary's ``wall_time_s`` includes the reset, i.e. the plume's spin-up.

    Args:
        env: an environment of the ``tasks`` domain (``tasks.load(...)``).
        policy: a plumesim.mission.policy.PlannerPolicy (a callable with a ``planner`` and
            ``last_output``).
        task: the task's name, recorded in the summary.
        strategy: the strategy's name, recorded in the summary.
        seed: the environment's seed, recorded in the summary.
        on_step: called as ``on_step(env, time_step, policy)`` after the reset and after every
            step (a video or a trace hooks in here); nothing else runs on the mission path.

    Returns:
        ``(summary, recorder)``: the mission summary (:meth:`plumesim.mission.log.MissionRecorder.summary`)
        and the recorder that holds every step.
    """
    return drive(flight(env, policy, task=task, strategy=strategy, seed=seed, on_step=on_step))


def flight(env, policy, *, task: str, strategy: str, seed: int | None, on_step: StepObserver | None = None):
    """:func:`run_mission` as a generator, one control step per ``next``.

    The summary's ``wall_time_s`` counts the time spent inside the generator only (the reset and
    its own steps), so that missions flown in turn (:func:`fly_together`) each count their own.

    Args:
        env: as for :func:`run_mission`.
        policy: as for :func:`run_mission`.
        task: as for :func:`run_mission`.
        strategy: as for :func:`run_mission`.
        seed: as for :func:`run_mission`.
        on_step: as for :func:`run_mission`.

    Yields:
        None, after the reset and after every control step but the last.

    Returns:
        ``(summary, recorder)``, as :func:`run_mission` (the generator's ``StopIteration.value``).
    """
    watch = Stopwatch()
    time_step = env.reset()
    recorder = MissionRecorder(
        task=task,
        strategy=strategy,
        seed=seed,
        source_true_xy=env.task.source_xy,
        success_radius_m=env.task.success_radius_m,
        planner_log=policy.planner.log,
    )
    if on_step is not None:
        on_step(env, time_step, policy)
    while True:
        watch.pause()
        yield
        watch.resume()
        action = policy(time_step)
        obs = time_step.observation
        out = policy.last_output
        recorder.record(
            time_s=float(obs["time"][0]),
            position_xy=obs["position"][:2],
            heading_rad=float(obs["heading"][0]),
            velocity_xyz=obs["velocity"],
            depth_m=float(obs["depth"][0]),
            c_left=float(obs["chem_left"][0]),
            c_right=float(obs["chem_right"][0]),
            detect_left=bool(obs["chem_detected"][0] > 0.5),
            detect_right=bool(obs["chem_detected"][1] > 0.5),
            behaviour=out.behaviour,
            sub_behaviour=out.sub_behaviour,
        )
        time_step = env.step(action)
        if on_step is not None:
            on_step(env, time_step, policy)
        if time_step.last():
            break
    reason, detail = env.task.end_reason or "time_limit", env.task.end_detail
    recorder.finish(
        sim_time_s=float(time_step.observation["time"][0]),
        wall_time_s=watch.elapsed(),
        end_reason=f"{reason}: {detail}" if detail else reason,
    )
    return recorder.summary(), recorder


class Stopwatch:
    """The wall time spent inside a flight, stopped across each yield, so missions flown in turn count their own.

    Args:
        start: a ``time.perf_counter()`` reading it runs from; None for now.
    """

    def __init__(self, start: float | None = None):
        self._spent = 0.0
        self._since = time.perf_counter() if start is None else float(start)

    def pause(self) -> None:
        """Stop counting (at a yield)."""
        self._spent += time.perf_counter() - self._since

    def resume(self) -> None:
        """Count again (after a yield)."""
        self._since = time.perf_counter()

    def elapsed(self) -> float:
        """The time counted so far; call it while running.

        Returns:
            The seconds counted.
        """
        return self._spent + time.perf_counter() - self._since


def drive(generator):
    """Run a flight to its end.

    Args:
        generator: a flight, a generator such as :func:`flight`.

    Returns:
        What the generator returns.
    """
    while True:
        try:
            next(generator)
        except StopIteration as stop:
            return stop.value


def fly_together(flights) -> list:
    """Run flights in turn, one step of each per round, until each ends.

    The first round takes every flight to its first yield (its reset) before any flight steps, as
    missions that share one plume in lockstep need (plumesim.mission.scenarios.reusing_plumes).
    A flight that raises ends; the others go on.

    Args:
        flights: generators such as :func:`flight`.

    Returns:
        Their results in order: what each returned, or the exception a flight raised in its place.
    """
    results: list = [None] * len(flights)
    active = list(range(len(flights)))
    while active:
        still = []
        for i in active:
            try:
                next(flights[i])
                still.append(i)
            except StopIteration as stop:
                results[i] = stop.value
            except Exception as exc:  # noqa: BLE001 - a failed mission is data; the others fly on
                results[i] = exc
        active = still
    return results
