"""The resumable results file of a batch: one JSON line per mission, appended as missions finish.

A rerun with the same file skips every mission already done there (a failed mission's row is
retried); a file that is not one is refused with :class:`ResultsFileError`, and a row that could
not be written whole is cut back off the file and raises :class:`ResultsWriteError`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from plumesim.atomic import json_default, write_text

__all__ = ["ResultsFile", "ResultsFileError", "ResultsWriteError", "read_rows", "compare_rows"]


class ResultsFileError(ValueError):
    """A results file that is not one (a line in the middle that is no row, bytes that are no text): one line saying where."""


class ResultsWriteError(OSError):
    """A row could not be appended whole (a full disk, ...): the file was cut back to its whole rows."""


_ROW_FIELDS = ("key", "task", "strategy", "seed", "status")


class ResultsFile:
    """A JSON-lines file of mission rows, appended as missions finish.

    On opening, a trailing line cut short by an interrupted write is dropped and rows repeated
    for the same mission are counted once (the last row that ran to the end, else the last one):
    the file is rewritten through a temporary file and :attr:`repairs` says what was dropped. A
    line before the last that is not a row, or bytes that are not UTF-8 text, raise
    :class:`ResultsFileError` naming the line: the file is left as it is (it may not be ours).
    """

    def __init__(self, path: str | os.PathLike, *, repair: bool = True):
        self.path = Path(path)
        self.repair = repair
        """Whether a repair (a cut-off last line dropped, repeats compacted) is written back; False only reads."""
        self._rows: dict[str, dict] = {}
        self.repairs: list[str] = []
        if self.path.exists():
            self._load()

    @property
    def rows(self) -> list[dict]:
        """One row per mission (its latest), in the order the rows were written."""
        return list(self._rows.values())

    def _load(self) -> None:
        if self.path.is_dir():
            raise ResultsFileError(f"{self.path}: is a folder, not a results file")
        data = self.path.read_bytes()
        lines = data.split(b"\n")
        if lines and lines[-1] == b"":
            lines.pop()  # the file ends with a newline
        kept: list[bytes] = []
        rows = 0
        for i, raw in enumerate(lines):
            if not raw.strip():
                continue
            last = i == len(lines) - 1
            try:
                row = self._parse(raw, i + 1)
            except ResultsFileError:
                if last:  # a write cut short: the only damage a crash can do
                    self.repairs.append(f"{self.path}: dropped a cut-off last line ({len(raw)} bytes)")
                    continue
                raise
            rows += 1
            key = row["key"]
            old = self._rows.pop(key, None)
            if old is not None and old.get("status") == "ok" and row.get("status") != "ok":
                row = old  # a failed retry does not hide a mission that ran
            self._rows[key] = row
            kept.append(raw)
        repeated = rows - len(self._rows)
        if repeated:
            self.repairs.append(f"{self.path}: {repeated} repeated row(s) of the same mission counted once (the last that ran)")
        if self.repair and (self.repairs or (data and not data.endswith(b"\n"))):
            write_text(
                self.path,
                "".join(json.dumps(r, separators=(",", ":"), default=json_default) + "\n" for r in self._rows.values()),
            )

    def _parse(self, raw: bytes, number: int) -> dict:
        where = f"{self.path}: line {number}"
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ResultsFileError(f"{where} holds bytes that are not UTF-8 text (at byte {exc.start}): not a results file "
                                   "of plumesim.evaluation.batch; remove the line or use another --out") from None  # fmt: skip
        try:
            row = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ResultsFileError(f"{where} is not JSON ({exc.msg}): {text[:40]!r}; only a cut-off last line is "
                                   "repaired: remove the line or use another --out") from None  # fmt: skip
        missing = [f for f in _ROW_FIELDS if not isinstance(row, dict) or f not in row]
        if missing or not isinstance(row["key"], str):
            raise ResultsFileError(f"{where} is not a mission row (no {', '.join(missing) or 'string key'}): "
                                   f"{text[:40]!r}; remove the line or use another --out")  # fmt: skip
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


def read_rows(path: str | os.PathLike) -> dict[str, dict]:
    """The rows of a results file by mission key (the last row of a key wins, as in :class:`ResultsFile`), read only.

    A line that is not a JSON object with a ``key`` raises :class:`ResultsFileError` naming the file and line.
    """
    rows: dict[str, dict] = {}
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as exc:
                raise ResultsFileError(f"{path}:{number}: not a JSON row ({exc.msg})") from None
            if not isinstance(row, dict) or not isinstance(row.get("key"), str):
                raise ResultsFileError(f"{path}:{number}: a row must be a JSON object with a string 'key'")
            rows[row["key"]] = row
    return rows


def compare_rows(a: dict[str, dict], b: dict[str, dict], *, ignore=("wall_time_s",)) -> list[str]:
    """The differences between two batches' rows (by mission key; key order within a row does not count).

    Fields in ``ignore`` (default the wall time, the one thing a rerun may change) are left out;
    every other value must be equal, floats bit for bit. Returns one line per difference, none if identical.
    """
    skip = set(ignore)
    out = [f"{k}: only in the first" for k in sorted(a.keys() - b.keys())]
    out += [f"{k}: only in the second" for k in sorted(b.keys() - a.keys())]
    for key in sorted(a.keys() & b.keys()):
        ra, rb = a[key], b[key]
        for field in sorted((ra.keys() | rb.keys()) - skip):
            if field not in ra or field not in rb:
                out.append(f"{key}: {field} only in the {'first' if field in ra else 'second'}")
            elif ra[field] != rb[field]:
                out.append(f"{key}: {field} = {ra[field]!r} against {rb[field]!r}")
    return out
