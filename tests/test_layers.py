"""The package's shape (docs/design.md, "Layers"): imports point down the layers, modules stay small,
and importing a layer's package (its configs) imports no MuJoCo."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Bottom to top; a module may import its own layer and the layers below it only. "front" is what
# serves the scripts and other frameworks (plumesim.cli, plumesim.benchmarks, the Gymnasium adapter plumesim.gym): above every layer, imported by none.
# "commands" is the command line (plumesim.commands, ``python -m plumesim``), the scripts' bodies: above the front and,
# as scripts/ is, above tasks: the only part of plumesim that imports tasks.
LAYERS = ("", "fields", "vehicle", "gnc", "planner", "mission", "render", "evaluation", "front", "commands")
FRONT = ("cli", "benchmarks", "gym", "learn")
COMMANDS = ("commands", "__main__")
MAX_LINES = 500


def _layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) >= 2 and parts[1] in COMMANDS:
        return "commands"
    if len(parts) >= 2 and parts[1] in FRONT:
        return "front"
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS) else ""


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
            if node.module == "plumesim":  # from plumesim import cli
                yield from (f"plumesim.{alias.name}" for alias in node.names)


def _modules():
    for path in sorted((ROOT / "plumesim").rglob("*.py")):
        yield ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__"), path


def test_imports_point_down_the_layers_only():
    upward = []
    for module, path in _modules():
        own = LAYERS.index(_layer(module))
        for target in _imports(path):
            top = target.split(".")[0]
            if top == "scripts" or (top == "tasks" and _layer(module) != "commands"):
                upward.append(
                    f"{module} imports {target} (plumesim never imports scripts, and only plumesim.commands imports tasks)"
                )
            elif target.startswith("plumesim.") and LAYERS.index(_layer(target)) > own:
                upward.append(f"{module} ({_layer(module) or 'top'}) imports {target} ({_layer(target)})")
    assert not upward, "\n".join(upward)


def test_the_layer_check_sees_an_upward_import():
    assert _layer("plumesim.vehicle.remus100") == "vehicle" and _layer("plumesim.validation") == ""
    assert _layer("plumesim.render") == "render" and _layer("plumesim.geometry") == ""
    assert _layer("plumesim.cli") == "front" and _layer("plumesim.benchmarks.plume") == "front"
    assert LAYERS.index(_layer("plumesim.gnc.control")) > LAYERS.index(_layer("plumesim.vehicle.state"))
    assert _layer("plumesim.commands.mission") == "commands" and _layer("plumesim.__main__") == "commands"
    assert LAYERS.index(_layer("plumesim.commands")) > LAYERS.index(_layer("plumesim.cli"))


def test_tasks_never_import_the_command_line():
    for path in sorted((ROOT / "tasks").rglob("*.py")):
        bad = [t for t in _imports(path) if t.startswith("plumesim.commands") or t == "plumesim.__main__"]
        assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


@pytest.mark.parametrize("folder", ["plumesim", "tasks", "scripts"])
def test_no_module_is_over_500_lines(folder):
    long = [
        f"{p.relative_to(ROOT)}: {n}" for p in (ROOT / folder).rglob("*.py") if (n := len(p.read_text().splitlines())) > MAX_LINES
    ]
    assert not long, long


def test_the_layers_packages_import_their_configs_without_mujoco():
    code = (
        "import sys\n"
        "from plumesim.fields import PlumeConfig, MeanderingFlowConfig\n"
        "from plumesim.vehicle import VehicleConfig, PresteroConfig, MujocoFluidConfig, SensorConfig\n"
        "from plumesim.gnc import AutopilotConfig, GuidanceConfig\n"
        "from plumesim.render import RenderConfig, VideoConfig\n"
        "from plumesim.planner import PlannerConfig, RobustPlannerConfig, FlowMothConfig\n"
        "import plumesim.render.backend\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('mujoco', 'dm_control')))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env={"PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"
