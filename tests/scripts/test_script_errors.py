"""Every script refuses a bad argument or an unwritable output before anything flies: exit 2, one line.

Most cases run in this process through each script's ``main(argv)`` (the scripts import in a
second each, and each case must fail before any mission flies, so a guard that fails the test
replaces the functions that would fly); a representative handful run through ``subprocess``,
as a user would, and the MUJOCO_GL cases (checked first in main, before MuJoCo is imported) all do.
"""

import ctypes.util
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ("demo", "run_mission", "monte_carlo", "render_video", "maneuver", "benchmark", "render_benchmark")
SEED_MAX = 2**32 - 1


def _load(name):
    spec = importlib.util.spec_from_file_location(f"_script_{name}", ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_MODULES = {}


def _script(name):
    if name not in _MODULES:
        _MODULES[name] = _load(name)
    return _MODULES[name]


def _no_flight(monkeypatch, module):
    """Make every way a script could start work fail the test: a bad argument must stop before them."""

    def flew(*args, **kwargs):
        raise AssertionError("the script started work before refusing its arguments")

    import plumesim.benchmarks
    import plumesim.benchmarks.render
    import plumesim.evaluation.batch
    import plumesim.mission.missions
    import plumesim.vehicle.maneuvers
    import tasks

    for owner, name in ((tasks, "load"), (plumesim.mission.missions, "run_mission"), (plumesim.evaluation.batch, "run_batch"),
                        (plumesim.vehicle.maneuvers, "run_maneuver"), (plumesim.benchmarks, "run_suites"),
                        (plumesim.benchmarks.render, "frame_rates")):  # fmt: skip
        monkeypatch.setattr(owner, name, flew)
    command = sys.modules[module.main.__module__]  # the script calls plumesim.commands' main
    for name in ("run_mission", "run_batch", "maneuver_report", "run_suites"):
        if hasattr(command, name):
            monkeypatch.setattr(command, name, flew)


def _refused(capsys, monkeypatch, tmp_path, name, argv):
    """Run ``name``'s main(argv) in tmp_path; it must exit 2 having written nothing. Returns the one stderr line."""
    module = _script(name)
    _no_flight(monkeypatch, module)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    try:
        code = module.main(argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before, "something was written"
    return lines[0]


@pytest.fixture
def places(tmp_path):
    """Outputs that cannot be written: a file where a folder is wanted, a path under a file, ..."""
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "a_dir").mkdir()
    (tmp_path / "holds" / "summary.json").mkdir(parents=True)
    return tmp_path


FOLDER_CASES = [
    (["--out", ""], "--out: '': must name a file or folder"),
    (["--out", "a_file"], "--out 'a_file': is a file; a folder is needed there"),
    (["--out", "a_file/sub"], "--out 'a_file/sub': is under"),
    (["--out", "/proc/self/plumesim"], "--out '/proc/self/plumesim': cannot be created: /proc/self refuses new files"),
]
SEED_CASES = [
    (["--seed", "-1"], f"--seed: -1: must be an integer seed in [0, {SEED_MAX}]"),
    (["--seed", str(SEED_MAX + 1)], f"--seed: {SEED_MAX + 1}: must be an integer seed in [0, {SEED_MAX}]"),
    (["--seed", "1.5"], f"--seed: '1.5': must be an integer seed in [0, {SEED_MAX}]"),
]
CASES = {
    "run_mission": FOLDER_CASES
    + SEED_CASES
    + [
        ([f"--time-limit-s={value}"], f"--time-limit-s: {value}: must be a finite number >= 0.1 and <= 86400")
        for value in ("nan", "inf", "-inf", "-5", "0", "1e9", "0.05", "1e-300")
    ]
    + [
        (["--time-limit-s", "1e-320"], "--time-limit-s: 1e-320: is subnormal (below 2.23e-308): must be a finite number"),
        (["--time-limit-s", "١٠"], "--time-limit-s: '١٠': must be a finite number"),  # Arabic-Indic digits
        (["--time-limit-s", "1_000"], "--time-limit-s: '1_000': must be a finite number"),
        (["--seed", "٣"], "--seed: '٣': must be an integer seed"),
        (["--seed", "３"], "--seed: '３': must be an integer seed"),  # a full-width digit
        (["--seed", "1_000"], "--seed: '1_000': must be an integer seed"),
        (["--seed", "3", "--seed", "5"], "--seed: is given twice (3, then 5): give it once"),
        (["--task", "straight", "--task", "meander"], "--task: is given twice ('straight', then 'meander'): give it once"),
        (["--out", "x" * 300], "has a name of 300 bytes: the file system takes at most 255"),
        (["--scenario", "/dev/zero"], "--scenario: '/dev/zero': not a regular file (a device, a pipe or a socket)"),
        (["--scenario", "s" * 300], "has a name of 300 bytes: the file system takes at most 255"),
        (["--scenario", "missing.json"], "--scenario: 'missing.json': no such file"),
        (["--out", "/".join(["d" * 200] * 21)], "bytes long: the file system takes paths under 4096"),
    ]
    + [
        (["--out", "holds"], "--out 'holds': holds a folder 'summary.json' where the file summary.json is to be written"),
        (["--task", "circle"], "--task: invalid choice: 'circle'"),
    ],
    "demo": FOLDER_CASES
    + SEED_CASES
    + [
        (["--no-video", "--video-fps", "10"], "--video-fps 10.0: is not used with --no-video"),
        (["--no-video", "--video-speedup", "5"], "--video-speedup 5.0: is not used with --no-video"),
        (["--video-fps", "nan"], "--video-fps: nan: must be a finite number > 0"),
        (["--video-fps", "1000"], "--video-fps: VideoConfig.fps = 1000.0: must be in [1, 240]"),
        (["--video-speedup=-inf"], "--video-speedup: -inf: must be a finite number > 0"),
    ],
    "render_video": SEED_CASES
    + [
        (["--out", ""], "--out: '': must name a file or folder"),
        (["--out", "a_dir"], "--out 'a_dir': is a folder; a file is needed there"),
        (["--out", "a_file/x.mp4"], "--out 'a_file/x.mp4': is under"),
        (["--out", "x.avi"], "--out 'x.avi': must end in .mp4"),
        (["--out", "/proc/self/x.mp4"], "--out '/proc/self/x.mp4': is not writable: /proc/self refuses new files"),
        (["--frames", "a_file"], "--frames 'a_file': is a file; a folder is needed there"),
        (["--duration", "inf"], "--duration: inf: must be a finite number >= 0.1"),
        (["--duration", "0"], "--duration: 0: must be a finite number >= 0.1"),
        (["--out", "v" * 300 + ".mp4"], "has a name of 304 bytes: the file system takes at most 255"),
        (["--start", "nan"], "--start: nan: must be a finite number >= 0"),
        (["--fps", "nan"], "--fps: nan: must be a finite number"),
        (["--width", "7"], "--width: RenderConfig.width_px = 7: must be an integer in [16, 8192]"),
        (["--task", "circle"], "--task: invalid choice: 'circle'"),
    ],
    "maneuver": [
        (["turn", "--thrust-n", "3.9", "--rudder-deg", "nan"], "--rudder-deg: nan: must be a finite number >= -20 and <= 20"),
        (["zigzag", "--thrust-n", "3.9", "--rudder-deg", "inf"], "--rudder-deg: inf: must be a finite number"),
        (["dive", "--thrust-n", "3.9", "--pitch-ref-deg", "nan"], "--pitch-ref-deg: nan: must be a finite number > -90 and < 90"),
        (["dive", "--thrust-n", "3.9", "--pitch-ref-deg=-inf"], "--pitch-ref-deg: -inf: must be a finite number"),
        (["speed", "--thrust-n", "nan"], "--thrust-n: nan: must be a finite number > 0"),
        (["speed", "--thrust-n", "3.9", "--timestep-s", "nan"], "--timestep-s: nan: must be a finite number > 0"),
        (
            ["speed", "--thrust-n", "3.9", "--timestep-s", "0.03"],
            "--timestep-s 0.03: VehicleConfig.timestep_s = 0.03: must be in [0.0005, 0.02]",
        ),
        (
            ["speed", "--thrust-n", "3.9", "--timestep-s", "0.015"],
            "--timestep-s 0.015: VehicleConfig.control_period_s = 0.1: must be a whole multiple of timestep_s = 0.015",
        ),
        (["speed", "--thrust-n", "3.9", "--duration", "inf"], "--duration: inf: must be a finite number >= 1 and <= 3600"),
        (["speed", "--thrust-n", "3.9", "--duration", "1e-9"], "--duration: 1e-9: must be a finite number >= 1 and <= 3600"),
        (["speed", "--thrust-n", "3.9", "--duration", "1e12"], "--duration: 1e12: must be a finite number >= 1 and <= 3600"),
        (
            ["speed", "--thrust-n", "3.9", "--rudder-deg", "5"],
            "--rudder-deg 5.0: the speed trial does not use it (the turn and zigzag trials do)",
        ),
        (
            ["turn", "--thrust-n", "3.9", "--pitch-ref-deg", "5"],
            "--pitch-ref-deg 5.0: the turn trial does not use it (the dive trial does)",
        ),
        (["dive", "--thrust-n", "3.9", "--rudder-deg", "5"], "--rudder-deg 5.0: the dive trial does not use it"),
    ],
    "monte_carlo": FOLDER_CASES
    + [
        (
            ["--seeds", "0-1000000000"],
            "seeds = '0-1000000000': more than 100000 seeds (a batch holds at most 100000 missions: its missions are held in memory, and 100000 take about 4 CPU-days",
        ),
        (["--seeds", f"0-{SEED_MAX + 1}"], f"each seed must be in [0, {SEED_MAX}]"),
        (["--seeds", "-3"], "part '-3' is not N or N-M with 0 <= N <= M"),
        (
            [
                "--seeds",
                "0-9999",
                "--tasks",
                "straight,meander,dynamic",
                "--strategies",
                "dual,flow",
                "--set",
                "planner.theta_tr_deg=10,20,30,40,50,60,70,80",
            ],
            "the batch holds 480000 missions (tasks x strategies x seeds x --set values): at most 100000",
        ),  # fmt: skip
        (
            ["--seeds", "0-99999", "--strategies", "dual,flow", "--tasks", "straight"],
            "the batch holds 200000 missions (tasks x strategies x seeds x --set values): at most 100000 (its missions are held in memory",
        ),
        (["--set", "planner.bogus=1"], "--set: planner.bogus = 1: is not a field of PlannerConfig"),
        (["--set", "wing.span=2"], "--set: overrides = 'wing.span': must be section.field with a section in planner, sensor"),
        (["--set", "planner.theta_tr_deg=abc"], "--set: planner.theta_tr_deg = 'abc': must be a finite number"),
        (["--set", "planner.theta_tr_deg=true"], "--set: planner.theta_tr_deg = True: must be a finite number"),
        (["--set", "planner.theta_tr_deg=NaN"], "--set: planner.theta_tr_deg = nan: must be a finite number"),
        (["--set", "planner.theta_tr_deg=15,95"], "--set: PlannerConfig.theta_tr_deg = 95.0: must be in (0, 90)"),
        (["--set", "scenario.time_limit_s=Infinity"], "--set: scenario.time_limit_s = inf: must be a finite number"),
        (["--set", "planner.n_r=2.5"], "--set: planner.n_r = 2.5: must be an integer"),
        (["--set", "vehicle.hydrodynamics=xyz"], "--set: vehicle.hydrodynamics = 'xyz': must be one of 'prestero', 'mujoco'"),
        (["--set", "planner.theta_tr_deg=15", "--set", "planner.theta_tr_deg=25"], "planner.theta_tr_deg is already set"),
        (["--set", "planner.theta_tr_deg=15,15"], "the value 15 is given twice"),
        (["--address", "ray://head:10001"], "--address 'ray://head:10001': is used by --backend ray only"),
        (["--backend", "serial", "--workers", "2"], "--workers 2: is not used by --backend serial"),
        (["--workers", "100000"], "--workers: 100000: must be an integer >= 1 and <= 256"),
        (["--strategies", "dual,bogus"], "--strategies 'dual,bogus': each must be one of"),
        (["--seeds", "٣"], "part '٣' is not N or N-M"),
        (["--seeds", "1_000"], "part '1_000' is not N or N-M"),
        (["--out", "r" * 300], "--out 'rrrrrrrrrr"),
        (
            ["--set", 'planner.theta_tr_deg={"a":1}'],
            "--set: planner.theta_tr_deg = {'a': 1}: is an object: the field holds one value",
        ),
        (["--set", "planner.n_r=[2]"], "--set: planner.n_r = [2]: is a list: the field holds one value, like 2"),
        (["--set", "sensor.threshold_gpm3=[1]"], "--set: sensor.threshold_gpm3 = [1]: is a list"),
        (["--set", "scenario.spin_up_s=1e12"], "--set: Scenario.spin_up_s = 1000000000000.0: must be in [0, 21600]"),
        (["--set", "plume.release_rate=1e12"], "--set: Scenario.plume.release_rate = 1000000000000.0: must be in (0, 10000]"),
        (["--set", "scenario.time_limit_s=86401"], "--set: Scenario.time_limit_s = 86401.0: must be in [0.1, 86400]"),
        (["--set", "scenario.success_radius_m=1e300"], "--set: Scenario.success_radius_m = 1e+300: must be in (0, 100]"),
        (["--set", "autopilot.heading_kp=1e300"], "--set: AutopilotConfig.heading_kp = 1e+300: must be in [0, 1200]"),
        (["--set", "guidance.kappa=1e300"], "--set: GuidanceConfig.kappa = 1e+300: must be in [0, 600]"),
        (["--set", "planner.theta_tr_deg=1e-320"], "--set: planner.theta_tr_deg = 1e-320: is subnormal"),
        (["--set", "planner.theta_tr_deg=1" + "0" * 400], "is too large for a float"),
        (["--backend", "serial", "--backend", "local"], "--backend: is given twice ('serial', then 'local'): give it once"),
    ],
    "benchmark": [
        (["--only", "plume,bogus"], "--only 'plume,bogus': each must be one of plume, vehicle, mission"),
        (["--only", ","], "--only ',': each must be one of"),
        (["--only", ""], "--only '': each must be one of"),
        (["--only", "plume", "--only", "mission"], "--only: is given twice ('plume', then 'mission'): give it once"),
    ],
    "render_benchmark": [
        (["--fly-to", value], f"--fly-to: {value}: must be a finite number >= 0 and <= 1800") for value in ("nan", "-1", "1e9")
    ],
}


@pytest.mark.parametrize(("name", "argv", "message"), [(n, a, m) for n, cases in CASES.items() for a, m in cases],
                         ids=lambda v: " ".join(v) if isinstance(v, list) else None)  # fmt: skip
def test_bad_argument_is_refused_before_anything_runs(capsys, monkeypatch, places, name, argv, message):
    line = _refused(capsys, monkeypatch, places, name, argv)
    assert message in line, line


@pytest.mark.skipif(importlib.util.find_spec("ray") is not None, reason="Ray is installed here")
def test_the_ray_backend_without_ray_is_refused_before_the_batch(capsys, monkeypatch, tmp_path):
    line = _refused(capsys, monkeypatch, tmp_path, "monte_carlo", ["--backend", "ray", "--out", "r"])
    assert "--backend 'ray': needs Ray, which is not installed: pip install 'plumesim[cluster]'" in line, line


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder (the /proc cases cover it)")
@pytest.mark.parametrize(("name", "argv"), [("run_mission", ["--out", "ro/out"]), ("monte_carlo", ["--out", "ro"]),
                                            ("render_video", ["--out", "ro/x.mp4"]), ("demo", ["--out", "ro/sub/deeper"])])  # fmt: skip
def test_read_only_parent_is_refused(capsys, monkeypatch, tmp_path, name, argv):
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro").chmod(0o555)
    try:
        line = _refused(capsys, monkeypatch, tmp_path, name, argv)
    finally:
        (tmp_path / "ro").chmod(0o755)
    assert "refuses new files" in line, line


def test_output_checks_accept_what_can_be_written_and_create_nothing(tmp_path):
    from plumesim.cli import check_output_dir, check_output_file

    assert check_output_dir("--out", tmp_path / "new" / "deeper", files=("summary.json",)) == tmp_path / "new" / "deeper"
    assert check_output_file("--out", tmp_path / "other" / "v.mp4", suffix=".mp4") == tmp_path / "other" / "v.mp4"
    (tmp_path / "old.mp4").write_bytes(b"old")
    check_output_file("--out", tmp_path / "old.mp4", suffix=".mp4")  # an existing file is replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.mp4"]  # the checks made no folder, left no probe


def _run(name, *args, env=None, cwd=None, timeout=120):
    environ = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.run([sys.executable, str(ROOT / "scripts" / f"{name}.py"), *args], capture_output=True, text=True,
                          timeout=timeout, env=environ, cwd=cwd or ROOT)  # fmt: skip


@pytest.mark.parametrize(
    ("name", "args", "message"),
    [
        ("run_mission", ["--out", "a_file/sub"], "run_mission.py: error: --out 'a_file/sub': is under"),
        ("run_mission", ["--out", ""], "run_mission.py: error: argument --out: '': must name a file or folder"),
        ("monte_carlo", ["--seeds", "0-1000000000", "--out", "r"], "more than 100000 seeds"),
        ("maneuver", ["turn", "--thrust-n", "3.9", "--rudder-deg", "nan"], "--rudder-deg: nan: must be a finite number"),
        ("demo", ["--seed", str(SEED_MAX + 1)], f"--seed: {SEED_MAX + 1}: must be an integer seed"),
    ],
)
def test_bad_arguments_through_a_subprocess(tmp_path, name, args, message):
    (tmp_path / "a_file").write_text("x")
    proc = _run(name, *args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert proc.stdout == ""  # nothing flew: a mission prints its account
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


_NO_OSMESA = ctypes.util.find_library("OSMesa") is None
_GL_CASES = [
    ("foo", "not a value MuJoCo and dm_control accept"),
    ("EGL", "did you mean 'egl'?"),
    pytest.param(
        "osmesa", "libOSMesa was not found", marks=pytest.mark.skipif(not _NO_OSMESA, reason="libOSMesa is installed here")
    ),
]
_NON_RENDERING = {"run_mission": [], "monte_carlo": ["--tasks", "straight", "--seeds", "0"],
                  "maneuver": ["speed", "--thrust-n", "3.9"], "benchmark": ["--only", "plume"]}  # fmt: skip
_RENDERING = {"render_video": ["--duration", "1"], "render_benchmark": ["--quick"]}


@pytest.mark.parametrize(("value", "reason"), _GL_CASES)
@pytest.mark.parametrize("name", sorted({**_NON_RENDERING, **_RENDERING}))
def test_unusable_mujoco_gl_exits_3_before_import(tmp_path, name, value, reason):
    args = {**_NON_RENDERING, **_RENDERING}[name]
    proc = _run(name, *args, "--out", str(tmp_path / "out"), env={"MUJOCO_GL": value}) if name in ("run_mission", "monte_carlo") \
        else _run(name, *args, env={"MUJOCO_GL": value}, cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.startswith(f"error: cannot render off-screen with MUJOCO_GL={value}: "), proc.stderr
    assert reason in proc.stderr and "MUJOCO_GL=osmesa" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.splitlines()) <= 3
    assert proc.stdout == "" and not list(tmp_path.iterdir())


@pytest.mark.parametrize("name", sorted(_NON_RENDERING))
def test_a_script_that_never_renders_accepts_rendering_switched_off(name):
    proc = _run(name, "--help", env={"MUJOCO_GL": "disable"})
    assert proc.returncode == 0, proc.stderr


def test_rendering_scripts_refuse_rendering_switched_off(tmp_path):
    proc = _run("render_video", "--out", str(tmp_path / "v.mp4"), env={"MUJOCO_GL": "off"})
    assert proc.returncode == 3 and "it switches rendering off" in proc.stderr, proc.stderr


@pytest.mark.parametrize("value", ["foo", "EGL"])
def test_demo_survives_an_unusable_mujoco_gl_at_import(tmp_path, value):
    # Reaching the argument check proves MuJoCo and dm_control imported: the mission would fly, without its video.
    proc = _run("demo", "--seed", "-1", env={"MUJOCO_GL": value}, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "--seed: -1: must be an integer seed" in proc.stderr and "Traceback" not in proc.stderr


def test_demo_skips_its_video_when_mujoco_gl_is_unusable(tmp_path):
    out = tmp_path / "demo"
    proc = _run("demo", "--out", str(out), env={"MUJOCO_GL": "foo"}, timeout=900)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.startswith("video skipped: cannot render off-screen with MUJOCO_GL=foo: "), proc.stderr
    names = sorted(p.name for p in out.iterdir())
    assert "mission.mp4" not in names and {"mission.npz", "summary.json", "trajectory.png", "plume.png"} <= set(names)
