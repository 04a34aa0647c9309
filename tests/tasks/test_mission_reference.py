"""Whole MuJoCo missions against numbers recorded from main (slow).

Seed 0 of straight, meander and dynamic with the dual strategy: the summary (declaration, time,
error, distance, evidence ...; the wall time apart) and a SHA-256 of every recorded column (the
trajectory, headings, readings, behaviours), and the planner's log. Changes meant to be pure
speed-ups must leave every one of them identical, bit for bit.

First recorded before issue 14's host-side speed-ups (which left it identical, as did the step
kernel and the near set); recorded again after the closed-form spin-up, which draws other straight
plumes; and again when the evidence gained ``peak_gain`` (None for dual: every other field, column
and the log without that key checked identical first). Floating point results may differ in the last bits on another CPU (BLAS kernels, libm),
and a deliberate physics change changes them too: then record it again, on the code before the
change, with ``PYTHONPATH=$PWD python tests/tasks/test_mission_reference.py --write``.
"""

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parent / "data" / "mission_reference.json"
TASKS = ("straight", "meander", "dynamic")


def fingerprint(task: str, seed: int = 0) -> dict:
    """The mission's summary less its wall time, the SHA-256 of each recorded column and of the planner log."""
    import tasks
    from plumesim.mission.missions import run_mission
    from plumesim.mission.policy import PlannerPolicy

    env = tasks.load(task, seed=seed)
    policy = PlannerPolicy("dual", control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
    summary, recorder = run_mission(env, policy, task=task, strategy="dual", seed=seed)
    summary = {k: v for k, v in summary.items() if k != "wall_time_s"}
    columns = {}
    for name, column in recorder.arrays().items():
        data = repr(column.tolist()).encode() if column.dtype == object else np.ascontiguousarray(column).tobytes()
        columns[name] = hashlib.sha256(data).hexdigest()
    log = json.dumps(recorder.planner_log.to_dict(), sort_keys=True, default=str).encode()
    # Through JSON, as stored (tuples become lists).
    return json.loads(
        json.dumps(
            {"summary": summary, "columns": columns, "planner_log": hashlib.sha256(log).hexdigest(), "steps": len(recorder)},
            default=str,
        )
    )


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_mission_is_the_recorded_one(task):
    want = json.loads(REFERENCE.read_text())[task]
    got = fingerprint(task)
    assert got["summary"] == want["summary"]
    assert got["steps"] == want["steps"]
    assert got["columns"] == want["columns"]
    assert got["planner_log"] == want["planner_log"]


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: PYTHONPATH=$PWD python tests/tasks/test_mission_reference.py --write")
    from plumesim.atomic import atomic_path

    reference = {task: fingerprint(task) for task in TASKS}
    with atomic_path(REFERENCE) as tmp:
        Path(tmp).write_text(json.dumps(reference, indent=1, sort_keys=True) + "\n")
    print(f"wrote {REFERENCE}")
