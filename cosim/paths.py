"""Every path cosim is given or derives, checked once, here, before any work starts.

The idea: a path is refused in one line naming the flag, the path and what is wrong with it
before anything is simulated or written, and every write that fails anyway (a disk filling
up meanwhile) is reported the same way with nothing partial left. Four kinds of check:

- [`name_problem`][cosim.paths.name_problem] / [`check_name`][cosim.paths.check_name]: a *name* that
  becomes part of a path (the scenario's ``name`` in ``runs/<name>-...``, ``tune --study``) stays
  one plain file-name component: not empty, no ``/`` or ``\\``, no NUL or other control character,
  not ``.``/``..`` nor starting with a dot, at most [`MAX_NAME_CHARS`][cosim.limits.MAX_NAME_CHARS]
  characters.
- [`check_output_dir`][cosim.paths.check_output_dir] /
  [`check_output_file`][cosim.paths.check_output_file]: an output place is of the right kind (a
  folder, a file, not under a file, not a symlink loop), new unless ``exist_ok``, within the length
  limits, and its nearest existing folder is writable (a read-only file system is named as such).
- [`check_input_file`][cosim.paths.check_input_file] /
  [`check_input_dir`][cosim.paths.check_input_dir]: an input exists, is of the right kind, is
  readable (a FIFO or device, which could block or never end, is refused).
- [`writing`][cosim.paths.writing]: a block that writes an output; an ``OSError`` (or database
  error, or Rerun's stopped writer) inside it becomes a [`WriteError`][cosim.errors.WriteError]
  naming the path and the cause. [`removed_on_failure`][cosim.paths.removed_on_failure] deletes what
  a failed block created.

Refusals are [`PathError`][cosim.paths.PathError] (an [`InputError`][cosim.yamlfile.InputError]:
exit code 2); faults while writing are [`WriteError`][cosim.errors.WriteError] (exit code 74).
"""

from __future__ import annotations

import errno
import os
import shutil
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from cosim.errors import WriteError, machine_cause, place_cause
from cosim.limits import MAX_COMPONENT_BYTES, MAX_NAME_CHARS, MAX_PATH_CHARS
from cosim.yamlfile import InputError


class PathError(InputError):
    """A path cosim refuses: ``flag`` (or file), ``path`` and ``message``, one line."""

    def __init__(self, flag: str, path: str | Path, message: str) -> None:
        super().__init__(flag, _shown(path), message)
        self.path = str(path)


def _shown(path: str | Path) -> str:
    """``path`` for a message: control characters escaped, at most 120 characters."""
    text = str(path).encode("unicode_escape", "backslashreplace").decode("ascii")
    return text if len(text) <= 120 else f"{text[:60]}...{text[-40:]} ({len(str(path))} chars)"


def name_problem(name: object) -> str | None:
    """Why ``name`` cannot be one component of a file name, or ``None`` if it can."""
    if not isinstance(name, str) or name == "":
        return "must be a non-empty name"
    if len(name) > MAX_NAME_CHARS:
        return f"{len(name)} characters is longer than cosim's limit of {MAX_NAME_CHARS}"
    if "/" in name or "\\" in name:
        return "must not hold / or \\ (it names a file inside cosim's output folder)"
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        return "must not hold control characters (NUL, newline, ...)"
    if name.startswith("."):
        return "must not start with a dot (., .. and hidden files are cosim's temporaries)"
    if len(name.encode("utf-8", "surrogatepass")) > MAX_COMPONENT_BYTES - 60:
        return f"is longer than {MAX_COMPONENT_BYTES - 60} bytes in UTF-8"
    return None


def check_name(source: str, key: str, name: object) -> None:
    """Refuse ([`InputError`][cosim.yamlfile.InputError] naming ``source`` and ``key``) a name
    that would not stay one plain file-name component
    ([`name_problem`][cosim.paths.name_problem])."""
    problem = name_problem(name)
    if problem is not None:
        raise InputError(source, key, problem)


def path_problem(path: str | Path) -> str | None:
    """Why the text of ``path`` cannot be a path here (NUL, too long), or ``None``."""
    text = os.fspath(path)
    if text == "":
        return "is empty"
    if "\0" in text:
        return "holds a NUL character"
    if len(text) > MAX_PATH_CHARS:
        return f"is {len(text)} characters long (at most {MAX_PATH_CHARS})"
    for part in Path(text).parts:
        if len(part.encode("utf-8", "surrogateescape")) > MAX_COMPONENT_BYTES:
            return f"has a component longer than {MAX_COMPONENT_BYTES} bytes"
    return None


def _stat(flag: str, path: Path) -> os.stat_result | None:
    """``os.stat`` of ``path``, ``None`` if nothing is there; [`PathError`][cosim.paths.PathError]
    for a symlink loop, a path through a file, or a folder we may not look into."""
    try:
        return os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise PathError(flag, path, "is a dangling symbolic link") from None
        return None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise PathError(flag, path, "is a symbolic link loop") from None
        if exc.errno == errno.ENOTDIR:
            raise PathError(flag, path, f"cannot be created: {_file_above(path)} is a file, "
                            "not a folder") from None
        if exc.errno == errno.ENAMETOOLONG:
            raise PathError(flag, path, "is too long for the file system") from None
        raise PathError(flag, path, f"cannot be checked: {exc.strerror}") from None


def _file_above(path: Path) -> Path:
    """The first ancestor of ``path`` that exists and is not a folder (for messages)."""
    for p in reversed(path.absolute().parents):
        if p.exists() and not p.is_dir():
            return p
    return path.parent


def _check_text(flag: str, path: Path) -> None:
    problem = path_problem(path)
    if problem is not None:
        raise PathError(flag, path, problem)


def _unwritable(folder: Path) -> str | None:
    """Why files cannot be made in ``folder`` (an existing folder), or ``None``."""
    if os.access(folder, os.W_OK | os.X_OK):
        return None
    cause = place_cause(folder)
    if cause == os.strerror(errno.EROFS):
        return f"{folder} is on a read-only file system"
    return f"{folder} is not writable"


def _check_creatable(flag: str, path: Path) -> None:
    """The nearest existing ancestor of ``path`` is a writable folder."""
    probe = path.absolute().parent
    while True:
        st = _stat(flag, probe)
        if st is not None:
            break
        probe = probe.parent
    if not stat.S_ISDIR(st.st_mode):
        raise PathError(flag, path, f"cannot be created: {probe} is a file, not a folder")
    why = _unwritable(probe)
    if why is not None:
        raise PathError(flag, path, f"cannot be created: {why}")


def check_output_dir(flag: str, path: str | Path, exist_ok: bool = False) -> Path:
    """Check an output folder before work starts: new (unless ``exist_ok``: then an
    existing one must be a writable folder), creatable (its nearest existing ancestor a
    writable folder), within the length limits. Returns it as a ``Path``."""
    path = Path(path)
    _check_text(flag, path)
    st = _stat(flag, path)
    if st is None:
        _check_creatable(flag, path)
        return path
    if not stat.S_ISDIR(st.st_mode):
        raise PathError(flag, path, "is a file, not a folder" if exist_ok else
                        "already exists (a file); choose a new directory")
    if not exist_ok:
        raise PathError(flag, path, "already exists; choose a new directory")
    why = _unwritable(path)
    if why is not None:
        raise PathError(flag, path, why.replace(f"{path} ", "", 1))
    return path


def check_output_file(flag: str, path: str | Path, exist_ok: bool = False,
                      parents: bool = True) -> Path:
    """Check an output file before work starts: not a folder, new (unless ``exist_ok``),
    in a writable folder; that folder may be missing (created later) only if ``parents``."""
    path = Path(path)
    _check_text(flag, path)
    st = _stat(flag, path)
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise PathError(flag, path, "is a folder, not a file")
        if not exist_ok:
            raise PathError(flag, path, "already exists; choose a new file")
        if not stat.S_ISREG(st.st_mode):
            raise PathError(flag, path, "is not a regular file")
    parent = path.absolute().parent
    pst = _stat(flag, parent)
    if pst is None and not parents:
        raise PathError(flag, path, f"cannot be created: the folder {path.parent} does not "
                        "exist")
    if pst is not None and not stat.S_ISDIR(pst.st_mode):
        raise PathError(flag, path, f"cannot be created: {path.parent} is a file, not a "
                        "folder")
    _check_creatable(flag, path)
    return path


def check_input_file(flag: str, path: str | Path) -> Path:
    """Check an input file: it exists, is a regular file (not a folder, FIFO or device, not
    a symlink loop) and is readable. Returns it as a ``Path``."""
    path = Path(path)
    _check_text(flag, path)
    st = _stat(flag, path)
    if st is None:
        raise PathError(flag, path, "no such file")
    if stat.S_ISDIR(st.st_mode):
        raise PathError(flag, path, "is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise PathError(flag, path, "is not a regular file")
    try:  # opening tells the truth (access() does not for root); a regular file never blocks
        with open(path, "rb"):
            pass
    except OSError as exc:
        raise PathError(flag, path, f"is not readable ({exc.strerror})") from None
    return path


def check_input_dir(flag: str, path: str | Path, what: str = "folder") -> Path:
    """Check an input folder: it exists, is a folder (not a file, not a symlink loop) and
    can be listed; ``what`` names it in the message ("no such run directory"). Returns it
    as a ``Path``."""
    path = Path(path)
    _check_text(flag, path)
    st = _stat(flag, path)
    if st is None:
        raise PathError(flag, path, f"no such {what}")
    if not stat.S_ISDIR(st.st_mode):
        raise PathError(flag, path, "is a file, not a folder")
    try:
        with os.scandir(path):
            pass
    except OSError as exc:
        raise PathError(flag, path, f"is not readable ({exc.strerror})") from None
    return path


@contextmanager
def writing(flag: str, path: str | Path, kept: str = "") -> Iterator[None]:
    """Run a block that writes the output ``path`` of ``flag``: a fault of the machine
    inside it (``OSError``, a database error, ``MemoryError``, Rerun's stopped file writer)
    becomes one [`WriteError`][cosim.errors.WriteError] naming the path and the cause (``kept``:
    what is safe, e.g. "earlier results are untouched"). Refusals (``InputError``) and
    signals pass through unchanged."""
    try:
        yield
    except (InputError, WriteError):
        raise
    except Exception as exc:
        cause = machine_cause(exc, path)
        if cause is None:
            raise
        raise WriteError(flag, path, cause, kept) from exc


@contextmanager
def removed_on_failure(*paths: str | Path) -> Iterator[None]:
    """Run a block that creates ``paths`` (files or folders); if it raises (anything,
    signals included), remove those of them that did not exist before it, so a failed
    creation (a partial ``study.db``, an empty output folder) leaves nothing behind."""
    new = [Path(p) for p in paths if not os.path.lexists(p)]
    try:
        yield
    except BaseException:
        for p in reversed(new):
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p, ignore_errors=True)
            else:
                try:
                    p.unlink()
                except OSError:
                    pass
        raise
