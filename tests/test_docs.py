"""The documentation's text: the README stays a front page, every dotted path and page it, the docs
pages and the package's docstrings and comments name resolves, the generated pages match their
JSON, the API reference documents arguments, returns and raises, and the text speaks of the code
only."""

import ast
import functools
import importlib
import importlib.util
import io
import re
import subprocess
import sys
import textwrap
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README_MAX_BYTES = 12 * 1024
MODULE_DOCSTRING_MAX_CHARS = 1500
PAGES = sorted([ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").rglob("*.md"), *(ROOT / "assets").rglob("*.md")])
# The package's sources; scripts/docs/ is left out: it names the generated pages it writes, which a checkout may not hold yet.
SOURCES = sorted(
    path
    for folder in ("plumesim", "tasks", "scripts", "tests")
    for path in (ROOT / folder).rglob("*.py")
    if "scripts/docs" not in path.relative_to(ROOT).as_posix()
)
DOTTED = re.compile(r"(?<![\w./-])(?:plumesim|tasks)(?:\.[A-Za-z_]\w*)+")
DATING = re.compile(
    r"\bissues? \d+|#\d+\b|\b(?:this|previous|earlier|last) session\b|\bas it was\s+then\b|\bmeasured\s+earlier\b", re.I
)
FILE_SUFFIXES = {"md", "py", "json", "jsonl", "png", "txt", "csv", "nc", "npz", "mp4", "parquet", "toml", "yml", "xml"}
# Hex of 7-40 digits with a letter and a digit; a float's mantissa (6.978645345245837e-05) is none.
COMMIT_HASH = re.compile(r"(?<!\.)\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}\b(?![-+]\d)")
# Every text file of the project: what a grep of it for tracker numbers and dating phrases sees.
TEXT_SUFFIXES = {".py", ".md", ".json", ".jsonl", ".toml", ".yml", ".yaml", ".txt", ".csv", ".xml", ".cfg", ".sh"}
TEXT_FILES = sorted(
    [
        ROOT / "README.md",
        ROOT / "CHANGELOG.md",
        ROOT / "Makefile",
        ROOT / "pyproject.toml",
        ROOT / "mkdocs.yml",
        *(
            path
            for folder in ("plumesim", "tasks", "tests", "scripts", "docs", "assets")
            for path in (ROOT / folder).rglob("*")
            if path.suffix in TEXT_SUFFIXES and path.is_file() and "__pycache__" not in path.parts
        ),
    ]
)
# A page of the repository named in a docstring or comment: docs/guide/tasks.md, assets/remus100/README.md, README.md.
PAGE_NAME = re.compile(r"(?<![\w/.-])((?:docs|assets)/[\w/.-]+?\.md|[A-Z][A-Z_]*\.md)\b")
# A section of a page named by its title: docs/design.md, "Layers"; the README's "Install"; README 'Results'.
SECTION = re.compile(
    r"(?<![\w/.-])((?:docs|assets)/[\w/.-]+?\.md|README(?:\.md)?)(?:'s|,)?\s+(?:section\s+)?[\"'“]([^\"'”\n]+)[\"'”]"
)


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
            if not _needs_an_extra(module_name, err):
                raise  # a module that exists, missing one of its own imports
            return _resolve_in_source(dotted, module_name, parts[i:])
        except ImportError as err:
            if not _needs_an_extra(module_name, err):
                raise
            return _resolve_in_source(dotted, module_name, parts[i:])
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                raise LookupError(f"{dotted}: {'.'.join(parts[:i])} has no {attr!r} along the path")
            obj = getattr(obj, attr)
        return obj
    raise LookupError(f"{dotted}: no importable module at its start")


def _needs_an_extra(module_name: str, err: ImportError) -> bool:
    """Whether ``module_name`` is one of ours that imports a package of an extra not installed here."""
    missing = getattr(err, "name", None) or getattr(err.__cause__, "name", None)
    ours = module_name.split(".")[0] in ("plumesim", "tasks") and importlib.util.find_spec(module_name) is not None
    return ours and bool(missing) and missing.split(".")[0] not in ("plumesim", "tasks")


def _resolve_in_source(dotted: str, module_name: str, attrs: list[str]) -> str:
    """A path into a module that cannot be imported here, checked against its source's definitions."""
    tree = ast.parse(Path(importlib.util.find_spec(module_name).origin).read_text())
    body = tree.body
    for attr in attrs:
        names = {}
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names[node.name] = getattr(node, "body", [])
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                    if isinstance(target, ast.Name):
                        names[target.id] = []
        if attr not in names:
            raise LookupError(f"{dotted}: {module_name} defines no {attr!r} along the path")
        body = names[attr]
    return dotted


@functools.cache
def source_text(path: Path) -> list[tuple[int, str]]:
    """The docstrings (of the module, its classes and functions, and the strings under attributes) and
    the comments of a Python file, each with its line."""
    source = path.read_text()
    texts = [
        (node.lineno, node.value.value)
        for node in ast.walk(ast.parse(source, str(path)))
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)
    ]
    tokens = tokenize.generate_tokens(io.StringIO(source).readline)
    texts += [(token.start[0], token.string) for token in tokens if token.type == tokenize.COMMENT]
    return sorted(texts)


@functools.cache
def headings(page: Path) -> set[str]:
    """The titles of a Markdown page's headings, without their backquotes (code blocks left out)."""
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.M | re.S)
    return {m.group(1).replace("`", "").strip() for m in re.finditer(r"^#{1,6}\s+(.+?)\s*$", text, re.M)}


def _source_id(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _check_sources(findings) -> None:
    """Assert that ``findings(path)`` (a list of lines) is empty for every source."""
    found = [f"{_source_id(path)}:\n  " + "\n  ".join(lines) for path in SOURCES if (lines := findings(path))]
    assert not found, "\n".join(found)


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


def test_no_file_names_a_tracker_number_commit_or_session():
    found = []
    for path in TEXT_FILES:
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            hits = DATING.findall(line) + COMMIT_HASH.findall(line)
            if hits:
                found.append(f"{_source_id(path)}:{number}: {hits}")
    assert not found, "\n".join(found)


def test_the_dating_check_sees_what_it_looks_for():
    issue, session, then = "issue" + " 14", "this " + "session", "as it was " + "then"
    assert DATING.findall(f"as {issue} asked, measured {session}, {then}") == [issue, session, then]
    commit = "6ae3" + "dc1"
    assert COMMIT_HASH.findall(f"flown at {commit}, 1200 missions, 0.5826 sigma") == [commit]
    assert COMMIT_HASH.findall("results/final600 and 4294967295") == []
    assert COMMIT_HASH.findall("-6.978645345245837e-05, 12345678e-05") == []
    assert {ROOT / "README.md", ROOT / "tests" / "test_docs.py", ROOT / "docs" / "data" / "benchmark.json"} <= set(TEXT_FILES)
    assert ROOT / "scripts" / "docs" / "pages.py" in TEXT_FILES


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


def _unresolved(path: Path) -> list[str]:
    lines = []
    for line, text in source_text(path):
        for name in dotted_paths(text):
            try:
                resolve(name)
            except LookupError as err:
                lines.append(f"line {line}: {err}")
    return lines


def _missing_pages(path: Path) -> list[str]:
    return [
        f"line {line}: {name}"
        for line, text in source_text(path)
        for name in PAGE_NAME.findall(text)
        if not (ROOT / name).is_file()
    ]


def _missing_sections(path: Path) -> list[str]:
    lines = []
    for line, text in source_text(path):
        for page, title in SECTION.findall(text):
            page_path = ROOT / ("README.md" if page.startswith("README") else page)
            if not page_path.is_file() or title.replace("`", "").strip() not in headings(page_path):
                lines.append(f"line {line}: {page}, {title!r}")
    return lines


def _long_module_docstring(path: Path) -> list[str]:
    docstring = ast.get_docstring(ast.parse(path.read_text()), clean=False) or ""
    if len(docstring) <= MODULE_DOCSTRING_MAX_CHARS:
        return []
    return [f"a module docstring of {len(docstring)} characters (move the rest to a docs page and name the page)"]


def test_every_dotted_path_in_the_package_text_resolves():
    _check_sources(_unresolved)


def test_every_page_the_package_text_names_exists():
    _check_sources(_missing_pages)


def test_every_section_the_package_text_names_exists():
    _check_sources(_missing_sections)


def test_no_module_docstring_is_longer_than_the_limit():
    _check_sources(_long_module_docstring)


def test_the_package_checks_see_what_they_look_for(tmp_path):
    module = tmp_path / "module.py"
    module.write_text(
        '"""See plumesim.flow.FlowGrid (docs/design.md, "Frames"; DESIGN.md)."""\n'
        "X = 1\n"
        '"""The string under X: the README\'s "Speed"."""\n'
        "# a comment: docs/guide/tasks.md, 'Seeds'\n"
    )
    texts = [text for _, text in source_text(module)]
    assert texts[0].startswith("See plumesim.flow.FlowGrid") and texts[1].startswith("The string under X") and len(texts) == 3
    names = [name for text in texts for name in PAGE_NAME.findall(text)]
    assert names == ["docs/design.md", "DESIGN.md", "docs/guide/tasks.md"]
    assert not (ROOT / "DESIGN.md").exists()
    sections = [found for text in texts for found in SECTION.findall(text)]
    assert sections == [("docs/design.md", "Frames"), ("README", "Speed"), ("docs/guide/tasks.md", "Seeds")]
    assert "Frames and sign conventions" in headings(ROOT / "docs" / "design.md")
    assert "Frames" not in headings(ROOT / "docs" / "design.md") and "Seeds" in headings(ROOT / "docs" / "guide" / "tasks.md")


# The API reference: every function and class a page of docs/reference renders documents its
# arguments, what it returns (or yields) and what it raises itself (Google style).
REFERENCE_PAGES = sorted((ROOT / "docs" / "reference").glob("*.md"))
DIRECTIVE = re.compile(r"^::: (\S+)((?:\n    .*)*)", re.M)


def _own_nodes(function: ast.AST):
    """The nodes of a function's body, nested functions and classes left out."""
    stack = list(function.body)
    while stack:
        node = stack.pop()
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
            yield node
            stack.extend(ast.iter_child_nodes(node))


def _sections(obj) -> set[str]:
    return {section.kind.value for section in obj.docstring.parse("google", warnings=False)} if obj.docstring else set()


def _raises(function) -> bool:
    tree = ast.parse(textwrap.dedent(function.source)).body[0]
    return any(isinstance(node, ast.Raise) and node.exc is not None for node in _own_nodes(tree))


def missing_sections(function, *, init_of=None) -> list[str]:
    """The Args/Returns/Yields/Raises sections a griffe function's docstring lacks (those of its class
    for an ``__init__``, ``init_of``)."""
    owner = init_of or function
    sections = _sections(owner) | (_sections(function) if init_of else set())
    tree = ast.parse(textwrap.dedent(function.source)).body[0]
    nodes = list(_own_nodes(tree))
    missing = [] if owner.docstring else ["a docstring"]
    if any(p.name not in ("self", "cls") for p in function.parameters) and "parameters" not in sections:
        missing.append("Args")
    if init_of is None:
        if any(isinstance(node, (ast.Yield, ast.YieldFrom)) for node in nodes):
            if not sections & {"yields", "returns"}:
                missing.append("Yields")
        elif not (function.returns is not None and str(function.returns) in ("None", "NoReturn")) and any(
            isinstance(node, ast.Return)
            and node.value is not None
            and not (isinstance(node.value, ast.Constant) and node.value.value is None)
            for node in nodes
        ):
            if "returns" not in sections:
                missing.append("Returns")
    if _raises(function) and "raises" not in sections:
        missing.append("Raises")
    return missing


def _rendered(obj, members):
    """The functions and classes a ``:::`` directive of ``obj`` renders, with the name the page gives them."""
    obj = obj.final_target if obj.is_alias else obj
    yield obj
    if members is False or not (obj.is_class or obj.is_module):
        return
    exported = set(obj.exports or []) if obj.is_module else set()
    names = members or [
        name
        for name, member in obj.members.items()
        if not name.startswith("_") and (not member.is_alias or name in exported) and not member.inherited
    ]
    for name in names:
        yield from _rendered(obj.all_members[name], None)


def _reference_problems(load) -> list[str]:
    yaml = pytest.importorskip("yaml")  # with mkdocs, in the docs extra
    problems = []
    for page in REFERENCE_PAGES:
        for match in DIRECTIVE.finditer(page.read_text()):
            options = yaml.safe_load(textwrap.dedent(match.group(2))) if match.group(2).strip() else {}
            members = ((options or {}).get("options") or {}).get("members")
            for obj in _rendered(load(match.group(1)), members):
                if obj.is_function and "property" not in obj.labels:
                    missing = missing_sections(obj)
                elif obj.is_class and "__init__" in obj.members and obj.members["__init__"].is_function:
                    dataclass = any("dataclass" in str(d.value) or str(d.value).endswith("config") for d in obj.decorators)
                    missing = [] if dataclass else missing_sections(obj.members["__init__"], init_of=obj)
                else:
                    continue
                if missing:
                    problems.append(f"{page.name}: {obj.path} lacks {', '.join(missing)}")
    return problems


def test_the_api_reference_documents_args_returns_and_raises():
    griffe = pytest.importorskip("griffe")
    packages = {name: griffe.load(name, search_paths=[str(ROOT)], docstring_parser="google") for name in ("plumesim", "tasks")}

    def load(path: str):
        package, _, rest = path.partition(".")
        return packages[package][rest] if rest else packages[package]

    problems = _reference_problems(load)
    assert not problems, "\n".join(problems)


def test_the_reference_check_finds_a_missing_section():
    griffe = pytest.importorskip("griffe")
    code = '''
def documented(a, b=1):
    """Add.

    Args:
        a: one.
        b: two.

    Returns:
        The sum.

    Raises:
        ValueError: a negative a.
    """
    if a < 0:
        raise ValueError(a)
    return a + b


def bare(a):
    """Add one."""
    if a < 0:
        raise ValueError(a)
    return a + 1


def walk(n):
    """Count."""
    yield from range(n)


class Thing:
    """A thing.

    Args:
        size: its size.
    """

    def __init__(self, size):
        if size < 0:
            raise ValueError(size)
'''
    with griffe.temporary_visited_module(code) as module:
        assert missing_sections(module["documented"]) == []
        assert missing_sections(module["bare"]) == ["Args", "Returns", "Raises"]
        assert missing_sections(module["walk"]) == ["Args", "Yields"]
        assert missing_sections(module["Thing"]["__init__"], init_of=module["Thing"]) == ["Raises"]
