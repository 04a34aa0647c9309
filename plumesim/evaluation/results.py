"""The resumable results file of a batch: one JSON line per mission, appended as missions finish.

A rerun with the same file skips every mission already done there (a failed mission's row is
retried); a file that is not one is refused with :class:`ResultsFileError`, and a row that could
not be written whole is cut back off the file and raises :class:`ResultsWriteError`. One batch
at a time writes a file: :func:`results_lock` (a lock file beside it, held while the batch runs).

What a results file may hold is bounded before anything is decoded: a regular file (not a
device such as /dev/zero, a pipe or a folder), lines of at most :data:`MAX_LINE_BYTES`, rows
nested at most :data:`MAX_NESTING` deep. :class:`ResultsFile` (a batch resuming, a report)
also checks each row's fields (:func:`row_problem`); :func:`read_rows` (a comparison) only the shape.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import json
import math
import os
import re
import stat
from pathlib import Path
from typing import Iterator

from plumesim.atomic import json_default, write_text
from plumesim.validation import SEED_MAX

__all__ = [
    "ResultsFile",
    "ResultsFileError",
    "ResultsWriteError",
    "ResultsLockedError",
    "MAX_LINE_BYTES",
    "MAX_NESTING",
    "read_rows",
    "compare_rows",
    "row_problem",
    "results_lock",
]

MAX_LINE_BYTES = 1 << 20
"""The longest line a results file may hold (1 MiB): a mission's row is a few kilobytes (an error
row's traceback included), so a longer line is not a row, and reading it would be unbounded."""
MAX_NESTING = 32
"""The deepest a row may nest (objects and lists): a row nests five levels (the evidence's points)."""


class ResultsFileError(ValueError):
    """A results file that is not one (a line in the middle that is no row, bytes that are no text): one line saying where."""


class ResultsWriteError(OSError):
    """A row could not be appended whole (a full disk, ...): the file was cut back to its whole rows."""


class ResultsLockedError(ResultsFileError):
    """The results file is being written by another batch (its process id in :attr:`pid`)."""

    def __init__(self, path, pid: str):
        self.path, self.pid = Path(path), pid
        super().__init__(f"{path} is in use by another batch (pid {pid}): let it finish, wait for it (plumesim mc --wait) "
                         "or use another --out")  # fmt: skip


_ROW_FIELDS = ("key", "task", "strategy", "seed", "status")
_CUT_ROW = re.compile(rb'\{\s*"key"\s*:')
"""How every row a batch writes begins: a last line cut off by a crash begins so too."""


def _open_regular(path) -> Iterator[tuple[int, bytes, bool]]:
    """The lines of the regular file ``path``: (number, bytes without the newline, whether one ended it).

    Raises ResultsFileError for a file that cannot be read, is not a regular file, or has a line
    longer than :data:`MAX_LINE_BYTES`.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a pipe opens at once, and is refused below
    except OSError as exc:
        raise ResultsFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    with os.fdopen(fd, "rb") as f:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file (a device, a pipe or a socket)"
            raise ResultsFileError(f"{path}: is {kind}, not a results file")
        number = 0
        try:
            while raw := f.readline(MAX_LINE_BYTES + 1):
                number += 1
                ended = raw.endswith(b"\n")
                if len(raw) > MAX_LINE_BYTES and not ended:
                    raise ResultsFileError(f"{path}: line {number} is longer than {MAX_LINE_BYTES} bytes: not a mission row "
                                           "of plumesim.evaluation.batch (remove it or use another --out)")  # fmt: skip
                yield number, raw[:-1] if ended else raw, ended
        except OSError as exc:
            raise ResultsFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _decode(raw: bytes, where: str, tail: str = ""):
    """One line as JSON; ResultsFileError naming ``where`` (and ending in ``tail``) for bytes that are
    not UTF-8 text or not JSON, or that nest deeper than MAX_NESTING."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ResultsFileError(f"{where} holds bytes that are not UTF-8 text (at byte {exc.start}): not a results file "
                               f"of plumesim.evaluation.batch{tail}") from None  # fmt: skip
    try:
        value = json.loads(text)
    except RecursionError:  # deeper than the interpreter's stack
        value, problem = None, f"nests deeper than {MAX_NESTING} levels"
    except ValueError as exc:  # JSONDecodeError, and an integer of more digits than Python converts
        raise ResultsFileError(f"{where} is not JSON ({getattr(exc, 'msg', exc)}): {text[:40]!r}{tail}") from None
    else:
        problem = _shape_problem(value, finite=False)
    if problem:
        raise ResultsFileError(f"{where} {problem}: not a mission row{tail}")
    return value


def _shape_problem(value, *, finite: bool) -> str | None:
    """Why ``value`` (decoded JSON) is no row's shape: nested deeper than MAX_NESTING, or (``finite``) a NaN or infinity."""
    stack = [(value, 1, "")]
    while stack:
        item, depth, path = stack.pop()
        if depth > MAX_NESTING:
            return f"nests deeper than {MAX_NESTING} levels"
        if isinstance(item, dict):
            stack.extend((v, depth + 1, f"{path}.{k}" if path else str(k)) for k, v in item.items())
        elif isinstance(item, list):
            stack.extend((v, depth + 1, f"{path}[{i}]") for i, v in enumerate(item))
        elif finite and isinstance(item, float) and not math.isfinite(item):
            return f"holds {path} = {item!r}: a row's numbers are finite"
    return None


def _real(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@functools.cache
def _fields():
    """(field, test, what is allowed) for each field a row may hold; the first five are required."""
    from plumesim.mission.registry import SCENARIOS
    from plumesim.planner import STRATEGIES

    point = (lambda v: isinstance(v, list) and len(v) == 2 and all(map(_real, v)), "must be [x, y] in m")
    mapping = (lambda v: isinstance(v, dict), "must be a JSON object")
    text = (lambda v: isinstance(v, str), "must be a string")
    flag = (lambda v: isinstance(v, bool), "must be true or false")
    number = (_real, "must be a number")
    return {
        "key": text,
        "task": (lambda v: isinstance(v, str) and v in SCENARIOS, f"must be a task, one of {', '.join(SCENARIOS)}"),
        "strategy": (lambda v: isinstance(v, str) and v in STRATEGIES, f"must be a strategy, one of {', '.join(STRATEGIES)}"),
        "seed": (lambda v: isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= SEED_MAX,
                 f"must be an integer seed in [0, {SEED_MAX}]"),  # fmt: skip
        "status": (lambda v: v in ("ok", "error"), "must be 'ok' or 'error'"),
        "vehicle": (lambda v: v in ("mujoco", "kinematic"), "must be 'mujoco' or 'kinematic'"),
        "overrides": mapping, "evidence": mapping, "versions": mapping,
        "time_in_behaviour_s": (lambda v: isinstance(v, dict) and all(map(_real, v.values())), "must map behaviours to seconds"),
        "declared": flag, "success": flag,
        "source_true": point, "source_estimate": point, "first_detection_xy": point,
        "error_m": number, "t_first_detection_s": number, "t_declared_s": number, "sim_time_s": number,
        "wall_time_s": number, "distance_m": number,
        "end_reason": text, "error": text, "traceback": text,
    }  # fmt: skip


def row_problem(row) -> str | None:
    """Why ``row`` is not a mission row as a batch writes it, in words (None if it is one).

    A row is a JSON object with a string ``key``, a known ``task`` (any name where the row holds a
    ``scenario`` of its own) and ``strategy``, an integer
    ``seed`` in [0, SEED_MAX] and a ``status`` of 'ok' or 'error'; its other known fields, where
    not null, have their types (a number for ``error_m``, [x, y] for ``source_estimate``, ...),
    and no number in it is NaN or infinite.
    """
    missing = [f for f in _ROW_FIELDS if not isinstance(row, dict) or f not in row]
    if missing or not isinstance(row["key"], str):
        return f"is not a mission row (no {', '.join(missing) or 'string key'})"
    own = isinstance(row.get("scenario"), dict)  # a scenario of its own (plumesim mc --scenario FILE) names its task
    for name, (test, allowed) in _fields().items():
        value = row.get(name)
        if name == "task" and own:
            test, allowed = (lambda v: isinstance(v, str) and v != ""), "must be the name of the row's scenario"
        if (value is not None or name in _ROW_FIELDS) and not test(value):
            shown = json.dumps(value, default=str)
            return f"has {name} = {shown if len(shown) <= 40 else shown[:37] + '...'}: {allowed}"
    return _shape_problem(row, finite=True)


class ResultsFile:
    """A JSON-lines file of mission rows, appended as missions finish.

    On opening, a trailing line cut short by an interrupted write is dropped and rows repeated
    for the same mission are counted once (the last row that ran to the end, else the last one):
    the file is rewritten through a temporary file and :attr:`repairs` says what was dropped. A
    line is taken for a cut-off write only when it is the last, has no newline, begins as a row
    does (``{"key":``) and is not JSON; any other line that is not a row (:func:`row_problem`),
    bytes that are not UTF-8 text, or a file that is no regular file raise
    :class:`ResultsFileError` naming the line: the file is left as it is (it may not be ours).
    """

    def __init__(self, path: str | os.PathLike, *, repair: bool = True):
        self.path = Path(path)
        self.repair = repair
        """Whether a repair (a cut-off last line dropped, repeats compacted) is written back; False only reads."""
        self._rows: dict[str, dict] = {}
        self.repairs: list[str] = []
        if os.path.lexists(self.path):
            self._load()

    @property
    def rows(self) -> list[dict]:
        """One row per mission (its latest), in the order the rows were written."""
        return list(self._rows.values())

    def _load(self) -> None:
        lines = [line for line in _open_regular(self.path) if line[1].strip()]
        rows = 0
        for number, raw, ended in lines:
            try:
                row = self._parse(raw, number)
            except ResultsFileError:
                if number == lines[-1][0] and not ended and _cut_off(raw):  # a write cut short: the only damage a crash can do
                    self.repairs.append(f"{self.path}: dropped a cut-off last line ({len(raw)} bytes)")
                    continue
                raise
            rows += 1
            key = row["key"]
            old = self._rows.pop(key, None)
            if old is not None and old.get("status") == "ok" and row.get("status") != "ok":
                row = old  # a failed retry does not hide a mission that ran
            self._rows[key] = row
        repeated = rows - len(self._rows)
        if repeated:
            self.repairs.append(f"{self.path}: {repeated} repeated row(s) of the same mission counted once (the last that ran)")
        if self.repair and (self.repairs or (lines and not lines[-1][2])):
            write_text(
                self.path,
                "".join(json.dumps(r, separators=(",", ":"), default=json_default) + "\n" for r in self._rows.values()),
            )

    def _parse(self, raw: bytes, number: int) -> dict:
        where = f"{self.path}: line {number}"
        row = _decode(raw, where, "; only a cut-off last line is repaired: remove the line or use another --out")
        problem = row_problem(row)
        if problem is not None:
            raise ResultsFileError(
                f"{where} {problem}: {raw[:40].decode(errors='replace')!r}; remove the line or use another --out"
            )
        return row

    @property
    def done_keys(self) -> set[str]:
        """The missions that ran to the end (a failed mission's row does not count: a rerun retries it)."""
        return {key for key, row in self._rows.items() if row.get("status") == "ok"}

    @property
    def failed_keys(self) -> set[str]:
        return {key for key, row in self._rows.items() if row.get("status") != "ok"}

    def append(self, row: dict) -> None:
        """Append ``row`` as one line, flushed and fsynced; a write that fails is cut back off (ResultsWriteError)."""
        data = (json.dumps(row, separators=(",", ":"), default=json_default) + "\n").encode()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        size = os.fstat(fd).st_size
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        except OSError as exc:
            try:
                os.ftruncate(fd, size)  # no cut line left behind
            except OSError:
                pass
            raise ResultsWriteError(exc.errno, f"{self.path}: the row of {row.get('key')} could not be written "
                                    f"({exc.strerror or exc}); the file keeps its {len(self._rows)} whole rows, "
                                    "a rerun resumes from them") from exc  # fmt: skip
        finally:
            os.close(fd)
        key = row["key"]
        self._rows.pop(key, None)
        self._rows[key] = json.loads(data)


def _cut_off(raw: bytes) -> bool:
    """Whether ``raw`` (a last line without a newline) reads as a row whose write was cut short."""
    if not _CUT_ROW.match(raw):
        return False
    try:
        json.loads(raw)
    except (ValueError, RecursionError):
        return True
    return False  # whole JSON: someone's line, not a cut one


def read_rows(path: str | os.PathLike) -> dict[str, dict]:
    """The rows of a results file by mission key (the last row of a key wins, as in :class:`ResultsFile`), read only.

    A line that is not a JSON object with a string ``key`` (or not text, or too long, or nested too
    deep) raises :class:`ResultsFileError` naming the file and line; the fields are not checked
    further (a comparison shows whatever they hold, NaN included).
    """
    rows: dict[str, dict] = {}
    for number, raw, _ in _open_regular(path):
        if not raw.strip():
            continue
        row = _decode(raw, f"{path}: line {number}")
        if not isinstance(row, dict) or not isinstance(row.get("key"), str):
            raise ResultsFileError(f"{path}: line {number} is not a row: a row is a JSON object with a string 'key'")
        rows[row["key"]] = row
    return rows


def _same(a, b) -> bool:
    """``a == b`` for decoded JSON, except that NaN equals NaN (a file equals itself)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(map(_same, a, b))
    return a == b


def compare_rows(a: dict[str, dict], b: dict[str, dict], *, ignore=("wall_time_s",)) -> list[str]:
    """The differences between two batches' rows (by mission key; key order within a row does not count).

    Fields in ``ignore`` (default the wall time, the one thing a rerun may change) are left out;
    every other value must be equal, floats bit for bit (NaN equal to NaN). Returns one line per
    difference, none if identical.
    """
    skip = set(ignore)
    out = [f"{k}: only in the first" for k in sorted(a.keys() - b.keys())]
    out += [f"{k}: only in the second" for k in sorted(b.keys() - a.keys())]
    for key in sorted(a.keys() & b.keys()):
        ra, rb = a[key], b[key]
        for field in sorted((ra.keys() | rb.keys()) - skip):
            if field not in ra or field not in rb:
                out.append(f"{key}: {field} only in the {'first' if field in ra else 'second'}")
            elif not _same(ra[field], rb[field]):
                out.append(f"{key}: {field} = {ra[field]!r} against {rb[field]!r}")
    return out


_HELD: dict[str, list] = {}
"""The results locks this process holds: lock file -> [its descriptor, how many times taken]."""


@contextlib.contextmanager
def results_lock(path: str | os.PathLike, *, wait: bool = False, say=None):
    """Hold the lock of the results file ``path`` for the block: one batch at a time writes a file.

    The lock is ``fcntl.flock`` on ``.<name>.lock`` beside the file, which holds the holder's
    process id while it is held and is removed when it is let go; the kernel releases the lock
    when the holder ends, however it ends (a SIGKILL leaves the file, not a lock: the next batch
    takes it). Held by another process: :class:`ResultsLockedError`, or with ``wait`` block
    until it is free (``say``, if given, is told once). Re-entrant in one process.
    """
    path = Path(path)
    lock_path = path.with_name(f".{path.name}.lock")
    key = os.path.realpath(lock_path)
    if key in _HELD:
        _HELD[key][1] += 1
        try:
            yield
        finally:
            _HELD[key][1] -= 1
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = _take_lock(path, lock_path, wait, say)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        _HELD[key] = [fd, 1]
        try:
            yield
        finally:
            del _HELD[key]
            os.unlink(lock_path)  # while still held: a batch waiting on this file takes the next one
    finally:
        os.close(fd)  # releases the lock


def _take_lock(path: Path, lock_path: Path, wait: bool, say) -> int:
    """The descriptor of ``lock_path``, locked; the file at ``lock_path`` when the lock was taken."""
    while True:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                if not wait:
                    raise ResultsLockedError(path, holder) from None
                if say is not None:
                    say(f"{path} is in use by another batch (pid {holder}): waiting for it to end")
                    say = None
                fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                if os.path.samestat(os.fstat(fd), os.stat(lock_path)):
                    return fd
            except FileNotFoundError:
                pass
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)  # its holder removed the file as it let go: lock the one there now
