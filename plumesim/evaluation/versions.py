"""What made a results row: the versions of plumesim (and its commit), MuJoCo, dm_control, NumPy and numba, and the CPU.

The same seed can fly another mission under another MuJoCo (4.2.0 moves the fins about 1e-7 rad
differently from 4.1.0 in a second, and a mission's decisions follow), and its last bits change
with the NumPy and numba builds: a row that does not say what made it cannot be compared. So
every row of a batch holds :func:`version_record` (the process that flew it: on a Ray cluster, the
node's), and :func:`check_versions` refuses to mix rows of other software (a batch resumed under
other versions, a report or a comparison of such files) unless asked to; rows made on another
CPU are said, not refused (a cluster's nodes may differ, with the same software).

Nothing here imports MuJoCo: the versions are read from the installed packages' metadata, the
commit from the checkout's ``.git`` files (no git needed); whether the checkout has changes not
committed asks ``git status`` where git is there.
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import platform
import subprocess
from collections import Counter
from pathlib import Path
from typing import Callable, Iterable, Mapping

from plumesim.evaluation.results import ResultsFileError

__all__ = ["SOFTWARE_FIELDS", "MixedVersionsError", "version_record", "git_commit", "describe_mix", "check_versions"]

SOFTWARE_FIELDS = ("plumesim", "plumesim_commit", "mujoco", "dm_control", "numpy", "numba")
"""The fields of a version record that must agree for rows to be mixed (the CPU is said, not refused)."""
_PACKAGES = {"mujoco": "mujoco", "dm_control": "dm-control", "numpy": "numpy", "numba": "numba"}
THIS_RUN = "this run"


class MixedVersionsError(ResultsFileError):
    """Rows made under other software versions, mixed without being asked to (one line saying which)."""


@functools.cache
def version_record() -> dict[str, str | None]:
    """This process's record (computed once): ``plumesim``, ``plumesim_commit`` (the checkout's commit,
    ending in ``-dirty`` when tracked files have changes; None outside a git checkout), ``mujoco``,
    ``dm_control``, ``numpy``, ``numba`` (None for a package that is not installed) and ``cpu``."""
    from plumesim import __version__

    record: dict[str, str | None] = {"plumesim": __version__, "plumesim_commit": git_commit(Path(__file__).parents[2])}
    for field, package in _PACKAGES.items():
        try:
            record[field] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            record[field] = None
    record["cpu"] = _cpu()
    return record


def git_commit(root: Path) -> str | None:
    """The commit checked out at ``root`` (read from ``root/.git``: a folder, or a worktree's file), with
    ``-dirty`` when git says tracked files have changes; None where ``root`` is no checkout."""
    dot_git = root / ".git"
    try:
        if dot_git.is_file():  # a worktree or a submodule: "gitdir: <path>"
            gitdir = Path(dot_git.read_text().partition("gitdir:")[2].strip())
            gitdir = gitdir if gitdir.is_absolute() else root / gitdir
        elif dot_git.is_dir():
            gitdir = dot_git
        else:
            return None
        common = gitdir / (gitdir / "commondir").read_text().strip() if (gitdir / "commondir").exists() else gitdir
        head = (gitdir / "HEAD").read_text().strip()
        commit = head if not head.startswith("ref:") else _resolve(head[4:].strip(), gitdir, common)
    except OSError:
        return None
    if commit is None:
        return None
    try:  # an argument list, no shell; git may be missing or refuse the folder (another owner)
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=20, check=False)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return commit
    return commit + "-dirty" if status.returncode == 0 and status.stdout.strip() else commit


def _resolve(ref: str, gitdir: Path, common: Path) -> str | None:
    for folder in (gitdir, common):
        if (folder / ref).is_file():
            return (folder / ref).read_text().strip()
    packed = common / "packed-refs"
    if packed.is_file():
        for line in packed.read_text().splitlines():
            sha, _, name = line.partition(" ")
            if name.strip() == ref:
                return sha
    return None


def _cpu() -> str:
    model = None
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() in ("model name", "Hardware", "cpu model", "Processor") and value.strip():
                    model = value.strip()
                    break
    except OSError:
        pass
    return f"{model or platform.processor() or 'unknown'} ({platform.machine() or os.uname().machine})"


def _where(label: str, n: int) -> str:
    return label if label == THIS_RUN else f"{n} row(s) of {label}"


def describe_mix(sources: Mapping[str, Iterable], fields: Iterable[str] = SOFTWARE_FIELDS) -> str | None:
    """How the version records of ``sources`` (label -> the records of its rows: a dict, or None for a
    row without one) differ in ``fields``, in one line; None where they agree (or none has a record)."""
    sources = {label: list(records) for label, records in sources.items()}
    unrecorded = {label: sum(not isinstance(r, dict) for r in records) for label, records in sources.items()}
    recorded = {label: [r for r in records if isinstance(r, dict)] for label, records in sources.items()}
    parts = []
    if any(unrecorded.values()) and any(recorded.values()):
        parts.append("no version record in " + ", ".join(_where(label, n) for label, n in unrecorded.items() if n))
    for field in fields:
        seen: dict[str, Counter] = {}
        for label, records in recorded.items():
            for record in records:
                seen.setdefault(str(record.get(field)), Counter())[label] += 1
        if len(seen) > 1:
            values = [f"{value} ({', '.join(_where(label, n) for label, n in where.items())})" for value, where in seen.items()]
            parts.append(f"{field} " + " against ".join(values))
    return "; ".join(parts) or None


def check_versions(sources: Mapping[str, Iterable], *, mix: bool = False, say: Callable[[str], None] | None = None) -> None:
    """Refuse to mix rows made under other software versions (:class:`MixedVersionsError`, one line)
    unless ``mix``; ``say`` (if given) is told of a mix allowed and of rows made on other CPUs."""
    sources = {label: list(records) for label, records in sources.items()}
    software = describe_mix(sources, SOFTWARE_FIELDS)
    if software and not mix:
        raise MixedVersionsError(f"rows made under other versions: {software}; pass --mix-versions to mix them anyway, "
                                 "or keep them apart (another --out)")  # fmt: skip
    if say is not None:
        if software:
            say(f"note: mixing rows made under other versions, as asked: {software}")
        cpu = describe_mix(sources, ("cpu",))
        if cpu:
            say(f"note: rows made on other CPUs: {cpu}")
