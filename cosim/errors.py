"""The boundary of the ``cosim`` command: every failure becomes one line and an exit code.

The idea: whatever goes wrong inside a sub-command, the user sees one line on stderr that
names the cause (the file, the key or flag, the path and the system's reason) and an exit
code that says whose fault it was; a traceback only with ``cosim --debug`` (or
``COSIM_DEBUG=1``), and then the full one. [`call_guarded`][cosim.errors.call_guarded] is that
boundary; the CLI ([`cosim.cli`][cosim.cli]) runs every sub-command through it, so a command never
handles this itself.

Exit codes (also in ``cosim --help`` and ``docs/robustness.md``):

- ``0``: done;
- ``1``: the results are saved, but something after them failed (e.g. the recording); or a
  scheme failed while running (an exception in its code, an unusable decision): nothing
  of that run is saved, earlier results stay;
- ``2``: bad input: a flag, a file's content, a path of the wrong kind (missing, a folder
  where a file is expected, already there, unwritable, a name that would leave its folder);
- ``70``: an internal error of cosim (a bug: please report the line; ``--debug`` shows where);
- ``74``: a fault of the machine while working: disk full, read-only or vanished place,
  permission or I/O error, a port in use, out of memory, a full output stream;
- ``128+n``: stopped by signal n (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).

The exit code belongs to the error: every error cosim raises on purpose is one of the family
rooted at [`CosimError`][cosim.errors.CosimError], whose ``exit_code`` the boundary uses (no list of
classes)::

    CosimError                 (not raised itself)
    +-- InputError        2    bad input, naming its source (file, flag) and key
    |   +-- UsageError         a flag or argument (TuningError, SweepError, ... of the commands)
    |   +-- LimitError         a run that would not fit cosim's limits (cosim.limits)
    |   +-- ScenarioError, PathError, PluginError (in their modules)
    +-- RunError          1    a run that failed while it ran, naming the scheme and the stage
    |   +-- SchemeFailure, AllocationError
    +-- MachineError      74   a fault of the machine: WriteError, StreamError
    +-- Stopped        128+n   a stop signal (a KeyboardInterrupt, see cosim.stopping)

The root derives from ``BaseException`` only so that [`Stopped`][cosim.errors.Stopped] can be a
``KeyboardInterrupt`` (which ``except Exception`` must not catch); every other branch is an
``Exception`` too (``ValueError``, ``RuntimeError``). Ordinary ``OSError``, ``MemoryError`` and
database errors (sqlite3, SQLAlchemy) that escape are classified as faults of the machine
([`machine_cause`][cosim.errors.machine_cause]), so a forgotten ``try`` still ends in one line;
anything else is an internal error (70).
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

EXIT_OK = 0
EXIT_PARTIAL = 1
EXIT_INPUT = 2
EXIT_INTERNAL = 70  # sysexits.h EX_SOFTWARE
EXIT_MACHINE = 74  # sysexits.h EX_IOERR

EXIT_CODES_HELP = (
    "exit codes: 0 done; 1 results saved but a later step failed, or a scheme failed while "
    "running (nothing of that run saved); 2 bad input (flags, files, "
    "paths); 70 internal error (a bug); 74 a fault of the machine (disk full, read-only or "
    "unwritable place, I/O error, port in use, out of memory, full output stream); "
    "128+n stopped by signal n (130 Ctrl-C, 143 SIGTERM). Add --debug for a traceback.")
"""The epilog of ``cosim --help``."""

DEBUG_ENV = "COSIM_DEBUG"
"""Environment variable: set to 1 for full tracebacks (as ``cosim --debug``)."""

MACHINE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EMFILE,
                            errno.ENFILE, errno.ENOMEM})
"""errno values that are a fault of the machine whatever the path (exit code 74)."""

_RERUN_WRITER = "File-writer thread shut down prematurely"


def note_kept(stop: BaseException, kept: str) -> None:
    """Say on a stop (a [`Stopped`][cosim.errors.Stopped] or a plain KeyboardInterrupt) what
    was kept; the CLI prints it in its one line ([`kept_of`][cosim.errors.kept_of])."""
    stop.kept = kept  # type: ignore[attr-defined]  # a note on a built-in exception too


def kept_of(stop: BaseException) -> str | None:
    """What [`note_kept`][cosim.errors.note_kept] noted on ``stop`` (``None``: nothing)."""
    return getattr(stop, "kept", None)


class CosimError(BaseException):
    """The root of cosim's errors: ``exit_code`` is what the ``cosim`` command exits with when
    one reaches it (the boundary, [`call_guarded`][cosim.errors.call_guarded], prints it as one
    line)."""

    exit_code = EXIT_INTERNAL


class InputError(CosimError, ValueError):
    """Input that cosim refuses: ``source`` (a file, a flag, or ``--set``), ``key`` (a dotted
    key, a line or ``<file>``) and ``message`` (what is wrong), printed as one line."""

    exit_code = EXIT_INPUT

    def __init__(self, source: str, key: str, message: str) -> None:
        self.source, self.key, self.message = source, key, message
        super().__init__(": ".join(part for part in (source, key, message) if part))


class UsageError(InputError):
    """A flag or argument is wrong; ``message`` names the flag."""

    def __init__(self, message: str) -> None:
        super().__init__("", "", message)


class LimitError(InputError):
    """A run that would not fit: ``key`` (a size) is beyond a limit of
    [`cosim.limits`][cosim.limits]."""


class RunError(CosimError, RuntimeError):
    """A run that failed while it ran (exit code ``EXIT_PARTIAL``): the message names the
    scheme and the stage (the time in the run, the task of a sweep)."""

    exit_code = EXIT_PARTIAL


class AllocationError(RunError, ValueError):
    """A scheme returned an unusable [`Allocation`][cosim.schemes.base.Allocation] (which field,
    why); the engine turns it into a [`SchemeFailure`][cosim.errors.SchemeFailure] naming the
    scheme.

    Raised by [`check_allocation`][cosim.schemes.base.check_allocation], with the field and
    the reason as its message.

    Examples
    --------
    >>> import numpy as np
    >>> from cosim import Allocation, AllocationError
    >>> from cosim.schemes.base import check_allocation
    >>> try:
    ...     check_allocation(Allocation(np.zeros(3), np.ones(3, bool)), (1, 3), 1.0, 1)
    ... except AllocationError as exc:
    ...     print(exc)
    Allocation.power_mw must be an array of shape (1, 3) [episodes, subnetworks], not (3,)
    """


class SchemeFailure(RunError):
    """A scheme failed while it ran (a [`RunError`][cosim.errors.RunError], exit code 1): an
    exception inside its code or an unusable [`Allocation`][cosim.schemes.base.Allocation].
    ``message`` is one line naming the scheme, the time, the cause and the plugin's frame
    (file:line); ``details`` the full traceback, for a log.

    Parameters
    ----------
    message : str
        The one line printed.
    details : str, optional
        The traceback (``cosim run`` writes it to ``<out>.failed.log``).

    Examples
    --------
    >>> import numpy as np
    >>> from cosim import Allocation, Scheme, SchemeFailure, load_scenario, simulate
    >>> class Negative(Scheme):
    ...     kind = "negative"
    ...     def allocate(self, view):
    ...         return Allocation(np.full(view.nonempty.shape, -1.0), view.nonempty)
    >>> sc = load_scenario("scenarios/n30.yaml", overrides=["horizon_steps=10"])
    >>> try:
    ...     simulate(sc, Negative("negative", {}), episodes=1)
    ... except SchemeFailure as exc:
    ...     print(exc.message)
    scheme 'negative' (negative) at t = 0 ms: Allocation.power_mw holds a negative power (-1 mW)
    """

    def __init__(self, message: str, details: str = "") -> None:
        super().__init__(message, details)  # both in args: SimPy re-raises type(e)(*e.args)
        self.message, self.details = message, details

    def __str__(self) -> str:
        return self.message

    def __reduce__(self) -> tuple[Any, ...]:  # crosses process boundaries (--jobs, Dask)
        return (type(self), (self.message, self.details))

    @classmethod
    def of(cls, scheme: Any, t: int, exc: BaseException) -> SchemeFailure:
        """The failure of ``scheme`` (a [`Scheme`][cosim.schemes.base.Scheme]) at ms ``t``."""
        if isinstance(exc, SchemeFailure):
            return exc
        kind = getattr(scheme, "kind", None) or type(scheme).__name__
        who = f"scheme {scheme.name!r} ({kind})"
        details = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        if isinstance(exc, AllocationError):
            return cls(f"{who} at t = {t} ms: {exc}", details)
        here = Path(__file__).resolve().parent
        frames = [f for f in traceback.extract_tb(exc.__traceback__)
                  if here not in Path(f.filename).resolve().parents]
        where = f" (at {frames[-1].filename}:{frames[-1].lineno} in {frames[-1].name})" \
            if frames else ""
        text = _first_line(exc)
        return cls(f"{who} failed at t = {t} ms: {type(exc).__name__}"
                   f"{': ' + text if text else ''}{where}", details)


class Stopped(CosimError, KeyboardInterrupt):
    """cosim was stopped by signal ``signum`` ([`cosim.stopping`][cosim.stopping]): exit code 128 +
    n. A ``KeyboardInterrupt``, so what cleans up on Ctrl-C does so for every stop."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(int(signum))  # args stay (signum,): SimPy re-creates exceptions
        self.signum = int(signum)
        self.exit_code = 128 + self.signum

    def __str__(self) -> str:
        return signal.Signals(self.signum).name


class MachineError(CosimError, Exception):
    """A fault of the machine (disk, permissions, ports, memory), printed as one line with
    exit code ``EXIT_MACHINE``; ``message`` names the place and the cause."""

    exit_code = EXIT_MACHINE

    def __init__(self, message: str) -> None:
        self.message = message
        super().__init__(message)


class WriteError(MachineError):
    """Writing ``path`` (an output of ``flag``) failed for ``cause``; nothing partial kept."""

    def __init__(self, flag: str, path: str | Path, cause: str, kept: str = "") -> None:
        self.flag, self.path, self.cause = flag, str(path), cause
        where = f"{flag}: " if flag else ""
        tail = f"; {kept}" if kept else ""
        super().__init__(f"{where}cannot write {path}: {cause}{tail}")


class StreamError(MachineError):
    """Standard output could not be written (``cosim run ... > /dev/full``)."""


def place_cause(path: str | Path) -> str | None:
    """Why the file system of ``path`` (or its nearest existing ancestor) refuses writes, if
    it visibly does: read-only, or no free space; else ``None``."""
    p = Path(path).absolute()
    while True:
        try:
            st = os.statvfs(p)
            break
        except OSError:
            if p.parent == p:
                return None
            p = p.parent
    if st.f_flag & os.ST_RDONLY:
        return os.strerror(errno.EROFS)
    if st.f_bavail == 0 or st.f_favail == 0:
        return os.strerror(errno.ENOSPC)
    return None


def _first_line(text: object) -> str:
    lines = [ln.strip() for ln in str(text).strip().splitlines() if ln.strip()]
    return lines[0] if lines else ""


def machine_cause(exc: BaseException, path: str | Path | None = None) -> str | None:
    """The one-line cause of ``exc`` if it is a fault of the machine (an ``OSError``, a
    sqlite/SQLAlchemy database error, ``MemoryError``, Rerun's stopped file writer), else
    ``None``. ``path`` (the place being written) refines a vague cause."""
    if isinstance(exc, MemoryError):
        return "out of memory"
    if isinstance(exc, OSError):
        cause = exc.strerror or _first_line(exc) or type(exc).__name__
        return cause
    mod = type(exc).__module__ or ""
    if mod.startswith("sqlite3") or mod.startswith("sqlalchemy"):
        orig = getattr(exc, "orig", None) or exc
        cause = _first_line(orig.args[0] if getattr(orig, "args", None) else orig)
        return f"database error: {cause or type(exc).__name__}"
    if isinstance(exc, RuntimeError) and _RERUN_WRITER in str(exc):
        found = place_cause(path) if path is not None else None
        return found or "the recording's file writer stopped (Rerun: " + _RERUN_WRITER + ")"
    return None


class _GuardedStream:
    """``sys.stdout`` as cosim uses it: a write that the OS refuses (a full disk or
    ``/dev/full`` behind a redirect) raises [`StreamError`][cosim.errors.StreamError] naming
    standard output, so the boundary prints one line; a closed pipe stays a ``BrokenPipeError``."""

    def __init__(self, stream: Any, name: str) -> None:
        self._stream, self._name = stream, name

    def _guard(self, fn: Callable[..., Any], *a: Any) -> Any:
        try:
            return fn(*a)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise StreamError(f"{self._name}: cannot write: "
                              f"{exc.strerror or exc}; output was cut short") from None

    def write(self, text: str) -> int:
        return self._guard(self._stream.write, text)

    def flush(self) -> None:
        self._guard(self._stream.flush)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


class _ClosedStream:
    """Standard output when cosim was started with it closed (``cosim run ... >&-``)."""

    def write(self, text: str) -> int:
        raise OSError(errno.EBADF, "it is closed")

    def flush(self) -> None:
        pass


def _silence_stdout() -> None:
    """Point file descriptor 1 at /dev/null: Python's final flush of a stream that failed
    would otherwise print 'Exception ignored' and change the exit code."""
    try:
        fd = sys.__stdout__.fileno() if sys.__stdout__ is not None else 1
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _mute() -> None:
    import logging

    logging.disable(logging.CRITICAL)
    sys.unraisablehook = lambda unraisable: None
    with contextlib.suppress(OSError):  # for the interpreter's last words
        sys.stderr = open(os.devnull, "w")  # noqa: SIM115


def mute_exit_noise() -> None:
    """After cosim's one line (an error, a stop), silence what libraries print while the
    interpreter exits (e.g. Dask's atexit callback tracing back over a closed cluster)."""
    import atexit

    atexit.unregister(_mute)  # once, and last: it runs before the libraries' own (LIFO)
    atexit.register(_mute)


def error_line(exc: BaseException) -> tuple[int, str]:
    """The exit code and the one line (without the ``cosim: error:`` prefix) for ``exc``."""

    if isinstance(exc, CosimError):
        return exc.exit_code, _first_line(exc)
    cause = machine_cause(exc)
    if cause is not None:
        name = getattr(exc, "filename", None)
        other = getattr(exc, "filename2", None)
        where = f"{name}: " if name else ""
        if other:
            where = f"{name} -> {other}: "
        return EXIT_MACHINE, f"{where}{cause}"
    text = _first_line(exc)
    return EXIT_INTERNAL, (f"internal error: {type(exc).__name__}"
                           f"{': ' + text if text else ''} (a bug in cosim; run with "
                           "--debug for the traceback)")


def debug_wanted(argv_flag: bool = False) -> bool:
    """``--debug`` given, or ``COSIM_DEBUG`` set to something other than ``0``/empty."""
    return argv_flag or os.environ.get(DEBUG_ENV, "") not in ("", "0")


def call_guarded(fn: Callable[[], int | None], debug: bool = False,
                 on_interrupt: Callable[[KeyboardInterrupt], int] | None = None) -> int:
    """Run ``fn()`` (a sub-command) and return its exit code; any exception becomes one
    line on stderr (``cosim: error: ...``) and the code of [`error_line`][cosim.errors.error_line],
    with the full traceback first if ``debug``. Standard output is guarded
    ([`StreamError`][cosim.errors.StreamError]) and flushed before returning, so a full output
    stream is reported here too. A Ctrl-C or SIGTERM goes to ``on_interrupt`` (re-raised when it is
    ``None``)."""
    stdout = sys.stdout
    sys.stdout = _GuardedStream(stdout if stdout is not None else _ClosedStream(),
                                "standard output")
    try:
        try:
            rc = int(fn() or 0)
            sys.stdout.flush()
            return rc
        finally:
            sys.stdout = stdout
    except KeyboardInterrupt as exc:
        if not debug:
            mute_exit_noise()
        if on_interrupt is None:
            raise
        return on_interrupt(exc)
    except BrokenPipeError:
        # `cosim run ... | head -1`: the reader left; results are already saved
        _silence_stdout()
        print("cosim: error: standard output was closed (broken pipe); output was cut short",
              file=sys.stderr)
        return EXIT_INPUT
    except Exception as exc:  # the boundary: one line, whatever it was
        if isinstance(exc, StreamError):
            _silence_stdout()
        if debug:
            traceback.print_exc(file=sys.stderr)
        code, line = error_line(exc)
        if not debug:
            mute_exit_noise()
        try:
            print(f"cosim: error: {line}", file=sys.stderr)
        except OSError:  # stderr itself is gone: the exit code is all that is left
            pass
        return code
