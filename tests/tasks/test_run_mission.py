"""scripts/run_mission.py: the JSON line, the written outputs, and bad arguments."""

import json
import subprocess
import sys
from pathlib import Path

from plumesim.mission.log import SUMMARY_KEYS, load_npz

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "run_mission.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=300)


def test_json_summary_and_outputs(tmp_path):
    out = tmp_path / "mission"
    proc = _run("--task", "straight", "--strategy", "flow", "--seed", "3", "--time-limit-s", "30", "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert tuple(summary) == SUMMARY_KEYS
    assert (summary["task"], summary["strategy"], summary["seed"]) == ("straight", "flow", 3)
    assert summary["sim_time_s"] == 30.0 and not summary["declared"] and summary["source_true"] == [50.0, 0.0]
    assert summary["time_in_behaviour_s"]["find_plume"] == 30.0  # no plume within 60 m of the start
    for name in ("mission.npz", "summary.json", "trajectory.png", "trajectory_source.png", "cl_dir.png", "heading.png"):
        assert (out / name).stat().st_size > 0, name
    log = load_npz(out / "mission.npz")
    assert log["position_xy"].shape == (300, 2) and log["summary"] == json.loads((out / "summary.json").read_text())
    assert not list(out.glob(".*")), "a temporary file was left behind"


def test_bad_arguments_exit_2():
    proc = _run("--task", "circle")
    assert proc.returncode == 2 and "invalid choice: 'circle'" in proc.stderr
    proc = _run("--seed", "-4")
    assert proc.returncode == 2 and "--seed: -4: must be an integer seed in [0, 4294967295]" in proc.stderr
