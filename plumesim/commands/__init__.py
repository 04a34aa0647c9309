"""The ``plumesim`` command: ``plumesim COMMAND [options]``, one command per script of a checkout.

Each command is a module here with ``build_parser(prog)`` and ``main(argv, prog)``; the script in
``scripts/`` calls the same ``main``, so a command and its script take the same options, print
the same outputs and exit with the same codes (plumesim.cli). The package is the front of the
project, above ``tasks`` (as ``scripts/`` is): a command's ``main`` checks ``MUJOCO_GL`` before
anything imports MuJoCo, then imports the rest; importing this package or a command module
imports neither MuJoCo nor numba, so ``plumesim --help`` is quick.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from plumesim import __version__, cli

COMMANDS = {
    "demo": ("demo", "demo.py"),
    "mission": ("mission", "run_mission.py"),
    "mc": ("mc", "monte_carlo.py"),
    "report": ("report", "batch_report.py"),
    "compare": ("compare", "compare_batches.py"),
    "video": ("video", "render_video.py"),
    "view": ("view", "view.py"),
    "maneuver": ("maneuver", "maneuver.py"),
    "bench": ("bench", "benchmark.py"),
    "render-bench": ("render_bench", "render_benchmark.py"),
}
"""Command name -> (its module in plumesim.commands, the script of a checkout that calls the same main)."""


def command_module(name: str):
    """The module of the command ``name`` (a key of :data:`COMMANDS`); imports no MuJoCo."""
    return importlib.import_module(f"{__name__}.{COMMANDS[name][0]}")


def _summary(module) -> str:
    first = (module.__doc__ or "").strip().splitlines()[0]
    return first.split(": ``")[0].rstrip(".").replace("``", "")


def build_parser() -> cli.ArgumentParser:
    lines = [f"  {name:<13} {_summary(command_module(name))} (scripts/{script})" for name, (_, script) in COMMANDS.items()]
    parser = cli.ArgumentParser(
        prog="plumesim",
        description="A REMUS 100 AUV tracing a chemical plume (MuJoCo, dm_control).\n\ncommands:\n" + "\n".join(lines),
        epilog="plumesim COMMAND --help prints a command's options, outputs and exit codes.",
    )
    parser.add_argument("--version", action="version", version=f"plumesim {__version__}")
    parser.add_argument("command", metavar="COMMAND", choices=tuple(COMMANDS), help="one of the commands above")
    parser.add_argument("args", nargs=argparse.REMAINDER, metavar="...", help="its options (plumesim COMMAND --help)")
    return parser


def main(argv=None) -> int:
    """``plumesim COMMAND ...``: the command's exit code; 2 (one line) for a missing or unknown command."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    return command_module(args.command).main(args.args, prog=f"plumesim {args.command}")
