"""Reading a results file, bounded, and comparing two batches' rows.

A results file is read only if it is a regular file whose lines are at most
:data:`MAX_LINE_BYTES` and whose rows nest at most :data:`MAX_NESTING` deep; anything else raises
:class:`ResultsFileError` naming the file and line. :func:`read_rows` checks only a row's shape
(a comparison shows whatever it holds); :mod:`plumesim.evaluation.results`, which re-exports these
names, checks each row's fields as well.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
from typing import Iterator

__all__ = ["ResultsFileError", "MAX_LINE_BYTES", "MAX_NESTING", "read_rows", "compare_rows"]

MAX_LINE_BYTES = 1 << 20
"""The longest line a results file may hold (1 MiB): a mission's row is a few kilobytes (an error
row's traceback included), so a longer line is not a row, and reading it would be unbounded."""
MAX_NESTING = 32
"""The deepest a row may nest (objects and lists): a row nests five levels (the evidence's points)."""


class ResultsFileError(ValueError):
    """A results file that is not one (a line in the middle that is no row, bytes that are no text): one line saying where."""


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
                    raise ResultsFileError(
                        f"{path}: line {number} is longer than {MAX_LINE_BYTES} bytes: not a mission row "
                        "of plumesim.evaluation.batch (remove it or use another --out)"
                    )
                yield number, raw[:-1] if ended else raw, ended
        except OSError as exc:
            raise ResultsFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def _decode(raw: bytes, where: str, tail: str = ""):
    """One line as JSON; ResultsFileError naming ``where`` (and ending in ``tail``) for bytes that are
    not UTF-8 text or not JSON, or that nest deeper than MAX_NESTING."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ResultsFileError(
            f"{where} holds bytes that are not UTF-8 text (at byte {exc.start}): not a results file "
            f"of plumesim.evaluation.batch{tail}"
        ) from None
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
    """Read the rows of a results file by mission key; the file is not changed.

    The last row of a key wins, as in :class:`ResultsFile`. The fields are not checked further
    than the key (a comparison shows whatever they hold, NaN included).

    Args:
        path: the results file.

    Returns:
        ``{key: row}``.

    Raises:
        ResultsFileError: a line that is not a JSON object with a string ``key`` (or not text,
            too long, or nested too deep), naming the file and line.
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
    """The differences between two batches' rows, by mission key.

    Every value must be equal, floats bit for bit (NaN equal to NaN); the order of the fields in a
    row does not count.

    Args:
        a: the first batch's rows (:func:`read_rows`).
        b: the second's.
        ignore: fields left out; by default the wall time, the one thing a rerun may change.

    Returns:
        One line per difference; none when the batches are identical.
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
