"""The ``plumesim`` command line (plumesim.commands): one command per script, the same options, outputs and exit codes."""

import ast
import importlib
import json
import os
import re
import runpy
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from plumesim.commands import COMMANDS, command_module
from plumesim.mission.log import SUMMARY_KEYS

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def _entry_point():
    """The function ``[project.scripts] plumesim`` names (what an installed ``plumesim`` calls)."""
    target = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]["plumesim"]
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


def _call(capsys, argv):
    """``plumesim ARGV`` through the entry point in this process: (exit code, stdout, stderr)."""
    try:
        code = _entry_point()(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_help_lists_every_command_and_imports_no_mujoco():
    code = (
        "import sys, runpy\n"
        "sys.argv = ['plumesim', '--help']\n"
        "try:\n    runpy.run_module('plumesim', run_name='__main__')\n"
        "except SystemExit as exc:\n    rc = exc.code\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'mujoco', 'dm_control', 'numba', 'tasks', 'matplotlib'})\n"
        "print('heavy:', heavy, 'rc:', rc)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=ENV, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "heavy: [] rc: 0"  # `python -m plumesim --help`, quick
    assert proc.stdout.startswith("usage: plumesim [-h] [--version] COMMAND ...")
    listed = re.findall(r"^  (\S+) +.+ \(scripts/(\w+\.py)\)$", proc.stdout, flags=re.M)
    assert listed == [(name, script) for name, (_, script) in COMMANDS.items()]
    for name in ("demo", "mission", "mc", "video", "maneuver", "bench", "view", "report", "compare"):
        assert name in COMMANDS


def test_every_script_is_a_command_calling_the_same_main():
    scripts = sorted(p.name for p in (ROOT / "scripts").glob("*.py"))
    assert scripts == sorted(script for _, script in COMMANDS.values())
    for name, (_, script) in COMMANDS.items():
        path = ROOT / "scripts" / script
        tree = ast.parse(path.read_text())
        # thin: a docstring, imports and the __main__ call; no parser or function of its own
        assert not [n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef, ast.Assign))], script
        namespace = runpy.run_path(str(path), run_name="_as_imported")
        assert namespace["main"] is command_module(name).main, script


def _options(parser):
    return sorted(s for action in parser._actions for s in action.option_strings) + sorted(
        a.dest for a in parser._actions if not a.option_strings
    )


def _help_options(text):
    """The option strings the help lists: each option's line starts with two spaces and its strings."""
    found = re.findall(r"^ {2}(-{1,2}[\w-]+)(?:[^,\n]*, (--[\w-]+))?", text.split("\noptions:\n")[1], flags=re.M)
    return sorted({s for pair in found for s in pair if s})


@pytest.mark.parametrize("name", list(COMMANDS))
def test_a_command_and_its_script_print_the_same_help(capsys, monkeypatch, name):
    script = ROOT / "scripts" / COMMANDS[name][1]
    monkeypatch.setattr(sys, "argv", [str(script), "--help"])
    with pytest.raises(SystemExit) as exc:
        runpy.run_path(str(script), run_name="__main__")  # as `python scripts/X.py --help` runs it
    assert exc.value.code == 0
    by_script = capsys.readouterr().out
    code, by_command, err = _call(capsys, [name, "--help"])
    assert code == 0, err
    assert by_command.startswith(f"usage: plumesim {name} ") and by_script.startswith(f"usage: {script.name} ")
    # the same text but for the program's name (and argparse's wrapping of the usage lines it sets)
    assert by_command.split("\n\n", 1)[1] == by_script.split("\n\n", 1)[1]
    parser = command_module(name).build_parser()
    flags = [s for s in _options(parser) if s.startswith("-")]
    assert _help_options(by_command) == sorted(set(flags) | {"-h", "--help"})


def test_a_bad_argument_exits_2_with_one_line_naming_the_option(capsys):
    code, out, err = _call(capsys, ["mission", "--seed", "-1"])
    assert code == 2 and out == ""
    assert err.strip() == "plumesim mission: error: argument --seed: -1: must be an integer seed in [0, 4294967295]"
    code, _, err = _call(capsys, ["mc", "--workers", "0", "--out", "never"])
    assert code == 2 and err.strip().splitlines() == [
        "plumesim mc: error: argument --workers: 0: must be an integer >= 1 and <= 256 (each is a process with its own MuJoCo and plume)"
    ]
    code, _, err = _call(capsys, ["maneuver", "turn", "--thrust-n", "3.9", "--bogus"])
    assert code == 2 and err.strip() == "plumesim maneuver: error: unrecognized arguments: --bogus"
    assert not Path("never").exists()


@pytest.mark.parametrize(("argv", "message"), [
    (["fly"], "plumesim: error: argument COMMAND: invalid choice: 'fly' (choose from 'demo', 'mission', "),
    ([], "plumesim: error: the following arguments are required: COMMAND"),
    (["--seed", "3"], "plumesim: error: "),
])  # fmt: skip
def test_an_unknown_or_missing_command_exits_2_with_one_line(capsys, argv, message):
    code, out, err = _call(capsys, argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith(message), err


def test_version(capsys):
    from plumesim import __version__

    code, out, _ = _call(capsys, ["--version"])
    assert code == 0 and out.strip() == f"plumesim {__version__}"


def test_mission_json_is_the_scripts(capsys):
    argv = ["--task", "straight", "--seed", "0", "--time-limit-s", "60", "--json"]
    code, out, err = _call(capsys, ["mission", *argv])
    assert code == 0, err
    by_command = json.loads(out.strip().splitlines()[-1])
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_mission.py"), *argv], capture_output=True, text=True,
                          timeout=300, env=ENV, cwd=ROOT)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    by_script = json.loads(proc.stdout.strip().splitlines()[-1])
    assert tuple(by_command) == tuple(by_script) == SUMMARY_KEYS
    assert (by_command["task"], by_command["seed"], by_command["sim_time_s"]) == ("straight", 0, 60.0)
    by_command.pop("wall_time_s"), by_script.pop("wall_time_s")
    assert by_command == by_script  # the same seed, the same mission, whichever way it is called


@pytest.mark.parametrize(("argv", "env", "message"), [
    (["maneuver", "speed", "--thrust-n", "3.9"], {"MUJOCO_GL": "foo"}, "error: cannot render off-screen with MUJOCO_GL=foo: "),
    (["view", "--seed", "3"], {"DISPLAY": None, "WAYLAND_DISPLAY": None}, "view: no display (neither DISPLAY nor WAYLAND_DISPLAY"),
    (["view", "--seed", "3"], {"DISPLAY": ":987", "WAYLAND_DISPLAY": None}, "view: no window can open on the display ':987' (GLFW: "),
])  # fmt: skip
def test_the_exit_code_3_cases_are_the_scripts(tmp_path, argv, env, message):
    environ = {k: v for k, v in {**ENV, **env}.items() if v is not None}
    proc = subprocess.run([sys.executable, "-m", "plumesim", *argv], capture_output=True, text=True, timeout=120, env=environ,
                          cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 3 and proc.stderr.startswith(message), proc.stderr
    assert proc.stdout == "" and "Traceback" not in proc.stderr and not list(tmp_path.iterdir())
