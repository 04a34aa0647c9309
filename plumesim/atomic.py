"""Writing files so that a reader never sees half of one: a temporary file beside the target, then a rename.

:func:`staged_folder` does the same for a group of files (a mission's log, summary and figures):
they are written into a hidden folder beside them and moved in only when all were written.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "staged_folder", "write_json", "write_text"]


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path in ``path``'s folder; on success it is renamed to ``path``, on error removed.

    The temporary name keeps ``path``'s suffix (or ``suffix``), so writers that pick a format
    from it (matplotlib, imageio) still do. An OSError that names no file (a full disk met by a
    writer) is given ``path`` as its ``filename``, so that what is said of it names the output.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=suffix if suffix is not None else path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes the file private; give it the usual mode
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and (not exc.filename or os.fspath(exc.filename) == tmp):
            exc.filename = str(path)
        raise


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def json_default(obj):
    """``json.dumps(..., default=json_default)``: NumPy scalars and arrays as plain numbers and lists."""
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def write_json(path, obj, **dump_kwargs) -> Path:
    """Write ``obj`` as JSON to ``path`` atomically."""
    dump_kwargs.setdefault("indent", 2)
    return write_text(path, json.dumps(obj, **dump_kwargs) + "\n")


@contextlib.contextmanager
def staged_folder(out_dir) -> Iterator[Path]:
    """Yield a hidden folder inside ``out_dir`` to write a group of files into; they appear together or not at all.

    On success every file written there is moved into ``out_dir`` (replacing files of the same
    names; renames need no space, so a full disk fails while writing, before any file moved); on
    an error the folder is removed with what it held and ``out_dir`` is left as it was.
    Sub-folders are not supported (a folder written there raises IsADirectoryError on moving).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".staging.", dir=out_dir))
    try:
        yield stage
        names = sorted(os.listdir(stage))
        for name in names:
            if (stage / name).is_dir():
                raise IsADirectoryError(f"{stage / name}: staged_folder moves files only")
        for name in names:
            os.replace(stage / name, out_dir / name)
    except OSError as exc:  # name the output, not the hidden folder (which is removed)
        where = Path(os.fspath(exc.filename)) if exc.filename else None
        exc.filename = (
            str(out_dir / where.relative_to(stage)) if where and where.is_relative_to(stage) else exc.filename or str(out_dir)
        )
        raise
    finally:
        shutil.rmtree(stage, ignore_errors=True)
