"""One plume-tracing mission in the dm_control environment, its record and its outputs.

:func:`run_mission` flies a policy (``plumesim.mission.policy.PlannerPolicy``) through an environment of
the ``tasks`` domain until the declaration or the time limit, recording every control step in
a :class:`~plumesim.mission.log.MissionRecorder` (the same recorder as the kinematic harness,
so both give the same summary). The environment is an argument: plumesim never imports
``tasks`` (DESIGN.md); ``scripts/run_mission.py`` builds it with ``tasks.load``. Its files and
figures are written by :func:`plumesim.evaluation.outputs.write_mission_outputs`.
"""

from __future__ import annotations

import time
from typing import Callable

from plumesim.mission.log import MissionRecorder

__all__ = ["run_mission"]

StepObserver = Callable[[object, object, object], None]
"""``on_step(env, time_step, policy)``, called after every control step (rendering hooks in here)."""


def run_mission(env, policy, *, task: str, strategy: str, seed: int | None, on_step: StepObserver | None = None):
    """Fly ``policy`` in ``env`` from reset to the declaration or the time limit: ``(summary, recorder)``.

    The summary's ``wall_time_s`` includes the reset, i.e. the plume's spin-up. ``on_step`` (if
    given) sees the environment after every step; nothing else runs on the mission path.
    """
    wall_start = time.perf_counter()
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
        wall_time_s=time.perf_counter() - wall_start,
        end_reason=f"{reason}: {detail}" if detail else reason,
    )
    return recorder.summary(), recorder
