"""What the scripts share: refusing a bad argument or an unwritable output before any work starts.

Every command of ``plumesim.commands`` (and so the script in ``scripts/`` that calls it) builds
its parser with :class:`ArgumentParser` (a usage error is one line on stderr and exit code 2),
parses numbers and seeds with the types here (each names the option, the value and what is
allowed), and checks every output path with :func:`check_output_dir` /
:func:`check_output_file` before it flies anything. The exit codes
(README, "Exit codes"):

- ``0``: done;
- ``1``: ``monte_carlo.py`` only: the batch ran, some missions failed (their errors are in the rows);
- ``2``: a bad argument, an output that cannot be written or an unreadable results file: nothing
  was flown or written;
- ``3``: the OpenGL backend named by ``MUJOCO_GL`` cannot be used (:func:`require_backend`);
- ``4``: an output could not be written once the work had started (a full disk, ...): what the
  script says names it; nothing half-written is left behind;
- ``130``: ``monte_carlo.py``: interrupted (Ctrl-C); its workers were stopped, a rerun resumes.

This module imports no MuJoCo: the scripts call :func:`require_backend` before anything does.
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import stat
import sys
import tempfile
from pathlib import Path
from typing import Callable, Iterable

from plumesim.validation import MAX_TIME_LIMIT_S, SEED_MAX, ascii_number, short_repr
from plumesim.vehicle.config import CONTROL_PERIOD_S

__all__ = [
    "EXIT_OK",
    "EXIT_FAILED_RUNS",
    "EXIT_USAGE",
    "EXIT_BACKEND",
    "EXIT_WRITE",
    "EXIT_INTERRUPTED",
    "UsageError",
    "ArgumentParser",
    "seed",
    "number",
    "output_path",
    "MAX_TIME_LIMIT_S",
    "check_input_file",
    "TIME_LIMIT_S",
    "check_output_dir",
    "check_output_file",
    "require_backend",
    "fail",
    "describe_write_error",
    "exit_on_bad_backend",
]

EXIT_OK = 0
EXIT_FAILED_RUNS = 1
EXIT_USAGE = 2
EXIT_BACKEND = 3
EXIT_WRITE = 4
EXIT_INTERRUPTED = 130


class UsageError(ValueError):
    """A bad argument: ``option value: allowed``, printed as one line by the scripts (exit 2)."""

    def __init__(self, option: str, value, allowed: str):
        self.option = option
        self.value = value
        self.allowed = allowed
        super().__init__(f"{option} {short_repr(value)}: {allowed}")


class _StoreOnce(argparse._StoreAction):
    """argparse's ``store``, refusing an option given twice (argparse would keep the last value silently)."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = namespace.__dict__.setdefault(_GIVEN, {})
        if option_string is not None and self.dest in given:
            raise argparse.ArgumentError(self, f"is given twice ({given[self.dest]!r}, then {values!r}): give it once")
        given[self.dest] = values
        setattr(namespace, self.dest, values)


_GIVEN = "_plumesim_given"
"""The namespace attribute where :class:`_StoreOnce` keeps what was given (removed before the namespace is returned)."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block): ``prog: error: --option value: allowed``, exit 2.

    An option that takes one value is refused when given twice (``--seed 3 --seed 5``), rather
    than the last one kept; repeatable options say so (``action="append"``).
    """

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)
        self.register("action", "store", _StoreOnce)

    def parse_known_args(self, args=None, namespace=None):
        namespace, extras = super().parse_known_args(args, namespace)
        namespace.__dict__.pop(_GIVEN, None)
        return namespace, extras

    def error(self, message: str):  # noqa: D401 - argparse's hook
        self.exit(EXIT_USAGE, f"{self.prog}: error: {' '.join(message.split())}\n")

    def fail(self, err: Exception | str):
        """Exit 2 with ``err`` (a :class:`UsageError`, a ConfigError or a message) on one line."""
        self.error(str(err))


def fail(code: int, message: str) -> int:
    """Print ``error: message`` on stderr and return ``code`` (for ``return fail(...)`` in a main)."""
    print(f"error: {message}", file=sys.stderr)
    return code


def describe_write_error(err: OSError, where=None) -> str:
    """An OSError met while writing outputs, in one line: what failed, where (the file the error
    names, else ``where``: the output being written), and that nothing half-written is left."""
    what = err.strerror or str(err)
    place = err.filename or where
    named = place is None or str(place) in what  # a ResultsWriteError names its file in its message
    return f"{what}{'' if named else f' ({place})'}; nothing half-written was left behind"


def seed(text: str) -> int:
    """An argparse type: an integer seed in [0, SEED_MAX] (plumesim.validation.check_seed's range), in ASCII digits."""
    try:
        value = ascii_number(text, int)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer seed in [0, {SEED_MAX}]") from None
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"{text}: must be an integer seed in [0, {SEED_MAX}]")
    return value


def number(
    *,
    kind: type = float,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    why: str = "",
) -> Callable[[str], float]:
    """An argparse type for a finite number with bounds: ``number(gt=0, le=86400, why="...")``.

    Only ASCII decimal numbers are taken (:func:`plumesim.validation.ascii_number`); NaN, infinities and
    subnormal floats (nonzero but below 2.2e-308, ``1e-320``: no number a user means) are always
    refused; ``why`` (if given) follows the allowed range, so an upper bound says what it protects.
    """
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g}")
    if ge is not None:
        parts.append(f">= {ge:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    noun = "an integer" if kind is int else "a finite number"
    allowed = f"must be {noun}" + (f" {' and '.join(parts)}" if parts else "") + (f" ({why})" if why else "")

    def parse(text: str):
        try:
            value = ascii_number(text, kind)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: {allowed}") from None
        if math.isfinite(value) and 0 < abs(value) < sys.float_info.min:
            raise argparse.ArgumentTypeError(f"{text}: is subnormal (below {sys.float_info.min:.3g}): {allowed}")
        if not math.isfinite(value) or (gt is not None and not value > gt) or (ge is not None and not value >= ge) \
                or (lt is not None and not value < lt) or (le is not None and not value <= le):  # fmt: skip
            raise argparse.ArgumentTypeError(f"{text}: {allowed}")
        return value

    parse.__name__ = kind.__name__  # argparse names the type in its own messages
    return parse


TIME_LIMIT_S = number(
    ge=CONTROL_PERIOD_S, le=MAX_TIME_LIMIT_S,
    why="seconds; at least one control step, at most a day, longer than a REMUS 100's battery lasts",
)  # fmt: skip
"""The argparse type of a mission's time limit on a command line (the bounds of ``Scenario.time_limit_s``)."""


def input_path(text: str) -> Path:
    """An argparse type for a file to read: an existing regular file, or a folder (a Zarr store); not a
    device (/dev/zero reads for ever), a pipe, or a path too long for the file system."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: no such file")
    try:
        _check_path_length("", text)
        mode = os.stat(text).st_mode
    except UsageError as exc:
        raise argparse.ArgumentTypeError(f"{short_repr(text)}: {exc.allowed}") from None
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{short_repr(text)}: {'no such file' if exc.errno == errno.ENOENT else exc.strerror}"
        ) from None
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise argparse.ArgumentTypeError(f"{short_repr(text)}: not a regular file (a device, a pipe or a socket)")
    return Path(text)


def output_path(text: str) -> Path:
    """An argparse type for an output path: refuses ``''`` (which would write into the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(
            f"{text!r}: must name a file or folder (an empty path would write into the current folder)"
        )
    return Path(text)


def _check_path_length(option: str, path) -> None:
    """Raise :class:`UsageError` for a path the file system cannot take: a component longer than its
    NAME_MAX (255 bytes on most) or the whole longer than PATH_MAX (4096 bytes)."""
    raw = os.fsencode(os.path.abspath(path))
    name_max, path_max = 255, 4096
    try:
        existing = _nearest_existing(Path(os.path.abspath(path)).parent)
        name_max, path_max = os.pathconf(existing, "PC_NAME_MAX"), os.pathconf(existing, "PC_PATH_MAX")
    except (OSError, ValueError):
        pass
    longest = max((len(part) for part in raw.split(b"/")), default=0)
    if longest > name_max:
        raise UsageError(option, str(path), f"has a name of {longest} bytes: the file system takes at most {name_max}")
    if len(raw) >= path_max:
        raise UsageError(option, str(path), f"is {len(raw)} bytes long: the file system takes paths under {path_max}")


def check_input_file(option: str, path) -> Path:
    """Raise :class:`UsageError` unless ``path`` is an existing regular file that can be read (not a
    folder, a device such as /dev/zero, a pipe; not a path too long for the file system)."""
    if path is None or not str(path).strip():
        raise UsageError(option, "" if path is None else str(path), "must name a file")
    _check_path_length(option, path)
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        what = "does not exist" if exc.errno == errno.ENOENT else f"cannot be read ({exc.strerror})"
        raise UsageError(option, str(path), what) from None
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file (a device, a pipe or a socket)"
        raise UsageError(option, str(path), f"is {kind}: a file is needed")
    if not os.access(path, os.R_OK):
        raise UsageError(option, str(path), "cannot be read (no permission)")
    return Path(path)


def _nearest_existing(path: Path) -> Path:
    """``path`` or its nearest existing ancestor; a component that is a file (not a folder) is refused."""
    path = Path(os.path.abspath(path))
    for candidate in (path, *path.parents):
        if candidate.exists() or candidate.is_symlink():
            return candidate
    return Path(path.anchor)


def _check_folder_can_be(option: str, folder: Path, shown: Path) -> None:
    """Raise unless ``folder`` is a writable folder or can be made one (its nearest existing ancestor is one)."""
    existing = _nearest_existing(folder)
    if not existing.is_dir():
        where = "is a file" if existing == Path(os.path.abspath(shown)) else f"is under {existing}, which is a file"
        raise UsageError(option, str(shown), f"{where}; a folder is needed there")
    try:  # os.access is not enough: root passes it on a read-only mount, and /proc refuses files anyway
        fd, probe = tempfile.mkstemp(prefix=".plumesim-write-check.", dir=existing)
    except OSError as exc:
        what = "cannot be created" if existing != Path(os.path.abspath(folder)) else "is not writable"
        raise UsageError(option, str(shown), f"{what}: {existing} refuses new files ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


def check_output_file(option: str, path, *, suffix: str | None = None) -> Path:
    """Raise :class:`UsageError` unless ``path`` can be written as a file (created or replaced).

    Refused: an empty path, an existing folder, a path under a file, a folder that cannot be
    created or written, an existing file that cannot be replaced, and (with ``suffix``) another
    suffix. Nothing is created (a probe file is made and removed in the nearest existing folder).
    """
    if path is None or not str(path).strip():
        raise UsageError(option, "" if path is None else str(path), "must name a file")
    _check_path_length(option, path)
    path = Path(path)
    if path.is_dir():
        raise UsageError(option, str(path), "is a folder; a file is needed there")
    if suffix is not None and path.suffix.lower() != suffix:
        raise UsageError(option, str(path), f"must end in {suffix}")
    _check_folder_can_be(option, path.parent, path)
    return path


def check_output_dir(option: str, path, files: Iterable[str] = ()) -> Path:
    """Raise :class:`UsageError` unless ``path`` is, or can be made, a folder where ``files`` can be written.

    ``files`` are the names the script will write there: each must not be a folder already.
    """
    if path is None or not str(path).strip():
        raise UsageError(
            option, "" if path is None else str(path), "must name a folder (an empty path would write into the current folder)"
        )
    _check_path_length(option, path)
    path = Path(path)
    for name in files:
        _check_path_length(option, path / name)
    if path.exists() and not path.is_dir():
        raise UsageError(option, str(path), "is a file; a folder is needed there")
    _check_folder_can_be(option, path, path)
    for name in files:
        target = path / name
        if target.is_dir():
            raise UsageError(option, str(path), f"holds a folder {name!r} where the file {name} is to be written")
        if target.exists() and not os.access(target, os.W_OK) and os.geteuid() != 0:
            raise UsageError(option, str(path), f"holds {name}, which cannot be replaced (not writable)")
    return path


def require_backend(*, renders: bool, dm_control: bool = True) -> str | None:
    """Check ``MUJOCO_GL`` before the script imports MuJoCo's users (``egl`` unless the user chose one).

    A value MuJoCo or dm_control would refuse at import (``foo``, ``EGL``), or ``egl`` / ``osmesa``
    without their library, breaks even a script that never renders, so every script calls this
    first; a script that never renders starts no backend (dm_control's is deferred to its first
    frame: plumesim.deferred_gl). ``renders=True`` also starts the backend once (:func:`probe_backend`) and refuses
    dm_control's "no rendering" values (``disable``, ``off``), which ``renders=False`` accepts.
    ``dm_control=False`` (a script that uses MuJoCo only) skips the import of dm_control's renderer.
    Returns None when usable, else the message of
    :class:`~plumesim.render.backend.RenderBackendError`; a script that cannot go on without it
    prints ``error: <message>`` and exits 3 (:data:`EXIT_BACKEND`).
    """
    from plumesim.render.backend import RenderBackendError, check_backend_name, import_renderers, probe_backend, select_backend

    select_backend()
    try:
        check_backend_name(renders=renders)
        if renders:
            probe_backend()
        if dm_control:
            import_renderers()
    except RenderBackendError as exc:
        return str(exc)
    return None


def exit_on_bad_backend(*, renders: bool, dm_control: bool = True) -> None:
    """:func:`require_backend`, exiting 3 with the message when the backend is unusable (first in a command's main)."""
    problem = require_backend(renders=renders, dm_control=dm_control)
    if problem is not None:
        print(f"error: {problem}", file=sys.stderr)
        sys.exit(EXIT_BACKEND)
