"""Whole MuJoCo missions against recorded references, bit for bit (slow).

Seed 0 of straight, meander and dynamic with the dual strategy. Each reference holds the summary
(less the wall time), a SHA-256 of every recorded column and of the planner's log. A change meant
to leave missions unchanged (a speed-up, a rewrite of text) must match them exactly.

Floating-point results differ in the last bits between CPUs (about 1e-12 m from the first steps,
with the same decisions), so the data holds one reference per CPU (:func:`cpu_key`). On a CPU with
none, the missions must match every recorded one within ``TOLERANCE``; record this CPU's on main
before measuring a change against it. MuJoCo versions differ by more (4.2.0 moves the fin servos
differently from 4.1.0, enough to change decisions), so the references are grouped by version
(:func:`mujoco_key`), and a version without references fails. ``make`` installs the versions of
``constraints.txt``, which the references were recorded with.

A deliberate physics change changes them all: record again, on the code before the change, with
``PYTHONPATH=$PWD python tests/tasks/test_mission_reference.py --write`` (this CPU's).
"""

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parent / "data" / "mission_reference.json"
TASKS = ("straight", "meander", "dynamic")
TOLERANCE = {"rel": 1e-9, "abs": 1e-6}
"""How close a mission flown on a CPU without a reference of its own must come to the recorded ones:
each number of its summary within a part in 1e9 or a micrometre (second, degree) of theirs; the
rest, the step count among it, exactly."""


def cpu_key() -> str:
    """The CPU that numba compiles for (``llvmlite``'s host CPU name) on this machine's architecture."""
    import platform

    import llvmlite.binding as llvm

    return f"{platform.machine()}/{llvm.get_host_cpu_name()}"


def mujoco_key() -> str:
    """The MuJoCo version the references of this machine's missions are grouped under."""
    import mujoco

    return f"mujoco {mujoco.__version__}"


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


def references_for(references: dict, version: str, cpu: str) -> tuple[dict | None, list[dict]]:
    """(this CPU's references, or None; the other CPUs') recorded under MuJoCo ``version``; a
    ``LookupError`` saying why when that version has none (another version's missions differ)."""
    if version not in references:
        raise LookupError(
            f"no mission reference for {version} (recorded: {', '.join(sorted(references))}): missions differ "
            "between MuJoCo versions, so they are not compared; install constraints.txt's versions "
            "(make test does) or record this version's with --write on main"
        )
    cpus = references[version]
    return cpus.get(cpu), [v for k, v in cpus.items() if k != cpu]


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_mission_is_the_recorded_one(task):
    try:
        own, others = references_for(json.loads(REFERENCE.read_text()), mujoco_key(), cpu_key())
    except LookupError as exc:
        pytest.fail(str(exc))
    got = fingerprint(task)
    if own is not None:  # bit for bit
        want = own[task]
        assert got["summary"] == want["summary"]
        assert got["steps"] == want["steps"]
        assert got["columns"] == want["columns"]
        assert got["planner_log"] == want["planner_log"]
    else:
        for want in (cpu[task] for cpu in others):
            assert got["steps"] == want["steps"]
            assert _close(got["summary"], want["summary"]), (got["summary"], want["summary"])


def test_references_are_looked_up_by_mujoco_version_then_cpu():
    refs = {"mujoco 4.1.0": {"x86_64/znver2": {"a": 1}, "x86_64/znver3": {"a": 2}}}
    assert references_for(refs, "mujoco 4.1.0", "x86_64/znver3") == ({"a": 2}, [{"a": 1}])
    assert references_for(refs, "mujoco 4.1.0", "aarch64/neoverse-v2") == (None, [{"a": 1}, {"a": 2}])
    with pytest.raises(LookupError, match=r"no mission reference for mujoco 4\.2\.0 \(recorded: mujoco 4\.1\.0\)"):
        references_for(refs, "mujoco 4.2.0", "x86_64/znver2")


def test_the_pinned_mujoco_has_references():
    """``constraints.txt`` (what make installs) pins a MuJoCo whose missions are recorded."""
    pins = dict(line.split("==") for line in (Path(__file__).parents[2] / "constraints.txt").read_text().split() if "==" in line)
    assert f"mujoco {pins['mujoco']}" in json.loads(REFERENCE.read_text())
    assert pins["mujoco-core"] == pins["mujoco"]


def _close(a, b) -> bool:
    """``a == b`` with every float within TOLERANCE (the types and shapes the same)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, **TOLERANCE)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def test_a_mission_on_another_cpu_is_held_close_not_bit_for_bit():
    want = {"error_m": 1.2756299628387886, "declared": True, "source_estimate": [48.74277513462378, -0.2159107222252452]}
    drifted = {**want, "error_m": 1.2756299628372822, "source_estimate": [48.7427751346228, -0.21591072221067714]}
    assert _close(drifted, want) and drifted != want  # the AMD EPYC's straight mission against the Intel Xeon's
    assert not _close({**want, "error_m": 1.2757}, want)  # a tenth of a millimetre is a change
    assert not _close({**want, "declared": False}, want) and not _close({**want, "source_estimate": [48.7]}, want)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: PYTHONPATH=$PWD python tests/tasks/test_mission_reference.py --write")
    from plumesim.atomic import atomic_path

    reference = json.loads(REFERENCE.read_text()) if REFERENCE.exists() else {}
    reference.setdefault(mujoco_key(), {})[cpu_key()] = {task: fingerprint(task) for task in TASKS}
    with atomic_path(REFERENCE) as tmp:
        Path(tmp).write_text(json.dumps(reference, indent=1, sort_keys=True) + "\n")
    print(f"wrote {REFERENCE} ({mujoco_key()}, {cpu_key()})")
