"""The documentation's text: the README stays a front page, every dotted path it and the docs pages
name resolves, the generated pages match their JSON, and the text speaks of the code only."""

import importlib
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README_MAX_BYTES = 12 * 1024
PAGES = sorted([ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").rglob("*.md")])
DOTTED = re.compile(r"(?<![\w./-])(?:plumesim|tasks)(?:\.[A-Za-z_]\w*)+")
DATING = re.compile(
    r"\bissues? \d+|#\d+\b|\b(?:this|previous|earlier|last) session\b|\bas it was then\b|\bmeasured earlier\b", re.I
)
FILE_SUFFIXES = {"md", "py", "json", "jsonl", "png", "txt", "csv", "nc", "npz", "mp4", "parquet", "toml", "yml", "xml"}
COMMIT_HASH = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}\b")


def _page_id(path: Path) -> str:
    return str(path.relative_to(ROOT))


def dotted_paths(text: str) -> list[str]:
    """The ``plumesim.*`` and ``tasks.*`` paths a text names (file names such as ``tasks.md`` left out)."""
    return sorted({name for name in DOTTED.findall(text) if name.rsplit(".", 1)[1] not in FILE_SUFFIXES})


def resolve(dotted: str):
    """The object a dotted path names: the longest importable module, then attributes; else ``LookupError``."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        module_name = ".".join(parts[:i])
        try:
            obj = importlib.import_module(module_name)
        except ModuleNotFoundError as err:
            if err.name == module_name or (err.name and module_name.startswith(err.name + ".")):
                continue  # not a module: try a shorter one
            raise  # a module that exists, missing one of its own imports
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                raise LookupError(f"{dotted}: {'.'.join(parts[:i])} has no {attr!r} along the path")
            obj = getattr(obj, attr)
        return obj
    raise LookupError(f"{dotted}: no importable module at its start")


def test_the_readme_is_a_front_page_of_at_most_12_kb():
    size = (ROOT / "README.md").stat().st_size
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes: at most {README_MAX_BYTES} (move the rest into docs/)"


@pytest.mark.parametrize("page", PAGES, ids=_page_id)
def test_every_dotted_path_in_the_text_resolves(page):
    names = dotted_paths(page.read_text())
    missing = []
    for name in names:
        try:
            resolve(name)
        except LookupError as err:
            missing.append(str(err))
    assert not missing, f"{_page_id(page)} names paths that do not resolve:\n" + "\n".join(missing)


def test_the_path_check_finds_a_path_that_does_not_resolve():
    assert resolve("plumesim.mission.policy.PlannerPolicy").__name__ == "PlannerPolicy"
    assert resolve("tasks.load").__name__ == "load"
    assert resolve("plumesim.planner").__name__ == "plumesim.planner"
    for wrong in ("plumesim.flow.FlowGrid", "plumesim.mission.policy.PlannerPolicy.nothing", "tasks.unload"):
        with pytest.raises(LookupError):
            resolve(wrong)
    assert dotted_paths("see `plumesim.fields.plume.LagrangianPlume` and tasks.load(name)") == [
        "plumesim.fields.plume.LagrangianPlume",
        "tasks.load",
    ]
    assert dotted_paths("plumesim/planner/__init__.py, docs/tasks.md, (tasks.md), plumesim/Straight-v0") == []


@pytest.mark.parametrize("page", PAGES, ids=_page_id)
def test_the_text_names_no_tracker_number_commit_or_session(page):
    text = page.read_text()
    found = DATING.findall(text) + COMMIT_HASH.findall(text)
    assert not found, f"{_page_id(page)}: {found}"


def test_the_dating_check_sees_what_it_looks_for():
    assert DATING.findall("as issue 14 asked, measured this session") == ["issue 14", "this session"]
    assert COMMIT_HASH.findall("flown at 6ae3dc1, 1200 missions, 0.5826 sigma") == ["6ae3dc1"]
    assert COMMIT_HASH.findall("results/final600 and 4294967295") == []


def test_the_generated_pages_match_their_json():
    spec = importlib.util.spec_from_file_location("docs_pages", ROOT / "scripts" / "docs" / "pages.py")
    docs_pages = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(docs_pages)
    for path, make in docs_pages.PAGES.items():
        assert path.read_text() == make(), f"{path.relative_to(ROOT)} is out of date: run python scripts/docs/pages.py"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--runs", "0", "--out", "x.json"], "--runs '0': must be in [1, 20]"),
        (["--only", "plume,render", "--out", "x.json"], "--only 'plume,render': each must be one of plume, vehicle, mission"),
        (["--out", "x.txt"], "must end in .json"),
    ],
)
def test_the_benchmark_recorder_refuses_bad_arguments_before_any_run(tmp_path, args, message):
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "docs" / "record_benchmark.py"), *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert not list(tmp_path.iterdir())  # nothing written, no benchmark run
