"""The resumable results file of a batch: one JSON line per mission, appended as missions finish.

A rerun with the same file skips every mission already done there (a failed mission's row is
retried); a file that is not one is refused with :class:`ResultsFileError`, and a row that could
not be written whole is cut back off the file and raises :class:`ResultsWriteError`. One batch
at a time writes a file: :func:`results_lock` (a lock file beside it, held while the batch runs).

What a results file may hold is bounded before anything is decoded: a regular file (not a
device such as /dev/zero, a pipe or a folder), lines of at most :data:`MAX_LINE_BYTES`, rows
nested at most :data:`MAX_NESTING` deep. :class:`ResultsFile` (a batch resuming, a report)
also checks each row's fields (:func:`row_problem`); :func:`read_rows` (a comparison) only the shape.
The bounded reading and the comparison are :mod:`plumesim.evaluation.results_read`, re-exported here.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import json
import os
import re
from pathlib import Path

from plumesim.atomic import json_default, write_text
from plumesim.evaluation.results_read import (
    MAX_LINE_BYTES,
    MAX_NESTING,
    ResultsFileError,
    _cut_off,
    _decode,
    _open_regular,
    _shape_problem,
    compare_rows,
    read_rows,
)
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


class ResultsWriteError(OSError):
    """A row could not be appended whole (a full disk, ...): the file was cut back to its whole rows."""


class ResultsLockedError(ResultsFileError):
    """The results file is being written by another batch.

    Args:
        path: the results file.
        pid: the holder's process id, as its lock file says.
    """

    def __init__(self, path, pid: str):
        self.path, self.pid = Path(path), pid
        super().__init__(
            f"{path} is in use by another batch (pid {pid}): let it finish, wait for it (plumesim mc --wait) or use another --out"
        )


_ROW_FIELDS = ("key", "task", "strategy", "seed", "status")


AGENT_NAME_RULE = "1 to 40 of a-z, 0-9, _, - and ., starting with a letter"
"""What a learning agent's name in a row's ``strategy`` may be (plumesim.learn.evaluate_agent writes such rows)."""


def is_agent_name(value) -> bool:
    """Whether ``value`` may name a learning agent in a row's ``strategy`` (:data:`AGENT_NAME_RULE`, no planner's name)."""
    from plumesim.planner import STRATEGIES

    return isinstance(value, str) and re.fullmatch(r"[a-z][a-z0-9_.-]{0,39}", value) is not None and value not in STRATEGIES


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
        "seed": (
            lambda v: isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= SEED_MAX,
            f"must be an integer seed in [0, {SEED_MAX}]",
        ),
        "status": (lambda v: v in ("ok", "error"), "must be 'ok' or 'error'"),
        "vehicle": (lambda v: v in ("mujoco", "kinematic"), "must be 'mujoco' or 'kinematic'"),
        "overrides": mapping,
        "evidence": mapping,
        "versions": mapping,
        "agent": (lambda v: v is True, "must be true (a learning agent's row) or absent"),
        "time_in_behaviour_s": (lambda v: isinstance(v, dict) and all(map(_real, v.values())), "must map behaviours to seconds"),
        "declared": flag,
        "success": flag,
        "source_true": point,
        "source_estimate": point,
        "first_detection_xy": point,
        "error_m": number,
        "t_first_detection_s": number,
        "t_declared_s": number,
        "sim_time_s": number,
        "wall_time_s": number,
        "distance_m": number,
        "end_reason": text,
        "error": text,
        "traceback": text,
    }


def row_problem(row) -> str | None:
    """Why a row is not a mission row as a batch writes it.

    A row is a JSON object with a string ``key``, a known ``task`` (any name where the row holds a
    ``scenario`` of its own) and ``strategy`` (a planner's, or where the row says ``"agent": true``
    a learning agent's name: :data:`AGENT_NAME_RULE`), an integer ``seed`` in [0, SEED_MAX] and a
    ``status`` of 'ok' or 'error'. Its other known fields, where not null, have their types (a
    number for ``error_m``, [x, y] for ``source_estimate``, ...), and no number in it is NaN or
    infinite.

    Args:
        row: a decoded JSON line.

    Returns:
        The reason in words; None when it is a row.
    """
    missing = [f for f in _ROW_FIELDS if not isinstance(row, dict) or f not in row]
    if missing or not isinstance(row["key"], str):
        return f"is not a mission row (no {', '.join(missing) or 'string key'})"
    own = isinstance(row.get("scenario"), dict)  # a scenario of its own (plumesim mc --scenario FILE) names its task
    for name, (test, allowed) in _fields().items():
        value = row.get(name)
        if name == "task" and own:
            test, allowed = (lambda v: isinstance(v, str) and v != ""), "must be the name of the row's scenario"
        if name == "strategy" and row.get("agent") is True:  # an agent's name, apart from the planners'
            test, allowed = is_agent_name, f"must be an agent's name ({AGENT_NAME_RULE}), not a planner's"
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

    Args:
        path: the file; it need not exist yet.
        repair: write a repair back to the file; False only reads.

    Raises:
        ResultsFileError: the file is not a results file, naming the line.
    """

    def __init__(self, path: str | os.PathLike, *, repair: bool = True):
        self.path = Path(path)
        """The results file."""
        self.repair = repair
        """Whether a repair (a cut-off last line dropped, repeats compacted) is written back; False only reads."""
        self._rows: dict[str, dict] = {}
        self.repairs: list[str] = []
        """What opening the file dropped, one line each (a cut-off last line, repeated rows)."""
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
        """The missions whose latest row is an error: a rerun retries them."""
        return {key for key, row in self._rows.items() if row.get("status") != "ok"}

    def append(self, row: dict) -> None:
        """Append a row as one line, flushed and fsynced.

        Args:
            row: a mission's row, with its ``key``.

        Raises:
            ResultsWriteError: the write failed; what was written of the line is cut back off.
        """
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
            raise ResultsWriteError(
                exc.errno,
                f"{self.path}: the row of {row.get('key')} could not be written "
                f"({exc.strerror or exc}); the file keeps its {len(self._rows)} whole rows, "
                "a rerun resumes from them",
            ) from exc
        finally:
            os.close(fd)
        key = row["key"]
        self._rows.pop(key, None)
        self._rows[key] = json.loads(data)


_HELD: dict[str, list] = {}
"""The results locks this process holds: lock file -> [its descriptor, how many times taken]."""


@contextlib.contextmanager
def results_lock(path: str | os.PathLike, *, wait: bool = False, say=None):
    """Hold the lock of the results file ``path`` for the block: one batch at a time writes a file.

    The lock is ``fcntl.flock`` on ``.<name>.lock`` beside the file, which holds the holder's
    process id while it is held and is removed when it is let go; the kernel releases the lock
    when the holder ends, however it ends (a SIGKILL leaves the file, not a lock: the next batch
    takes it). Re-entrant in one process.

    Args:
        path: the results file.
        wait: block until another process's lock is free, instead of refusing.
        say: told once that the batch waits; None is silent.

    Yields:
        None, while the lock is held.

    Raises:
        ResultsLockedError: another process holds the lock (without ``wait``).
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
