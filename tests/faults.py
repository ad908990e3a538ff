"""Helpers of the fault-injection suite (tests/test_faults*.py): tiny scenarios, the CLI run
in-process, file kinds, and full or read-only places.

Full and read-only places are real file systems where the machine lets us mount a small tmpfs
(``mount -t tmpfs -o size=...``, as root on Linux); elsewhere (CI without mount rights) they
are injected at the OS call instead: ``open``/``os.open`` under the place raise
``OSError(ENOSPC)`` (full) and ``os.access``/``os.statvfs`` report a read-only file system
(``EROFS``); ``COSIM_TEST_NO_MOUNT=1`` forces the injection. Tests that need the real
kernel behaviour (SQLite writing into a full disk,
a subprocess) skip under injection, with the reason.
"""

from __future__ import annotations

import builtins
import errno
import hashlib
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.cli import main

ROOT = Path(__file__).resolve().parents[1]
N30 = ROOT / "scenarios" / "n30.yaml"
TINY = ["--set", "deployment.subnetworks=3", "--set", "horizon_steps=20", "--set", "episodes=2"]


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    """``cosim ARGV`` in this process: (exit code, stdout, stderr stripped)."""
    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err.strip()


def one_line(err: str, *words: str) -> None:
    """``err`` is one line (no traceback) holding every one of ``words``."""
    assert "Traceback" not in err, err
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, (w, err)


def snapshot(folder: Path) -> dict[str, str]:
    """Relative path -> sha256 of every file under ``folder`` (to prove nothing changed)."""
    out = {}
    for p in sorted(Path(folder).rglob("*")):
        if p.is_file():
            out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def file_kinds(base: Path) -> dict[str, Path]:
    """Every kind of file a path can name, made under ``base``: missing, a folder, binary,
    empty, truncated YAML, a symlink loop, a FIFO, a NUL byte inside."""
    base.mkdir(parents=True, exist_ok=True)
    kinds = {"missing": base / "missing.yaml", "folder": base / "folder"}
    kinds["folder"].mkdir(exist_ok=True)
    kinds["binary"] = base / "binary.yaml"
    kinds["binary"].write_bytes(bytes(range(128, 256)) * 8)
    kinds["empty"] = base / "empty.yaml"
    kinds["empty"].write_text("")
    kinds["truncated"] = base / "truncated.yaml"
    kinds["truncated"].write_text(N30.read_text()[:300])
    kinds["nul"] = base / "nul.yaml"
    kinds["nul"].write_bytes(b"name: x\n\0\0\0\n")
    loop = base / "loop.yaml"
    if not os.path.lexists(loop):
        os.symlink(loop.name, loop)
    kinds["loop"] = loop
    fifo = base / "fifo.yaml"
    if not fifo.exists():
        os.mkfifo(fifo)
    kinds["fifo"] = fifo
    return kinds


def _can_mount() -> bool:
    """Whether a tmpfs can be mounted here (``COSIM_TEST_NO_MOUNT=1`` forces injection)."""
    if os.environ.get("COSIM_TEST_NO_MOUNT"):
        return False
    if not sys.platform.startswith("linux") or os.geteuid() != 0:
        return False
    probe = Path(f"/tmp/cosim-mount-probe-{os.getpid()}")
    probe.mkdir(exist_ok=True)
    try:
        ok = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(probe)],
                            capture_output=True).returncode == 0
        if ok:
            subprocess.run(["umount", str(probe)], capture_output=True)
        return ok
    except OSError:
        return False
    finally:
        probe.rmdir()


CAN_MOUNT = _can_mount()
REAL_ONLY = pytest.mark.skipif(not CAN_MOUNT, reason="needs a real tmpfs (mount as root); "
                               "this machine allows only the injected variant")


class Place:
    """A folder that is full or read-only: ``path``, ``real`` (a mounted tmpfs) or injected
    (see the module's docstring); ``seed(name, text)`` writes an earlier result first."""

    def __init__(self, path: Path, kind: str, real: bool) -> None:
        self.path, self.kind, self.real = path, kind, real

    def under(self, p: object) -> bool:
        try:
            return Path(os.fspath(p)).absolute().is_relative_to(self.path)
        except (TypeError, ValueError):
            return False


def _inject(place: Place, monkeypatch: pytest.MonkeyPatch) -> None:
    code = errno.ENOSPC if place.kind == "full" else errno.EROFS
    real_open, real_os_open = builtins.open, os.open
    real_access, real_statvfs, real_mkdir = os.access, os.statvfs, os.mkdir

    def writes(mode: str) -> bool:
        return any(c in mode for c in "wax+")

    def fake_open(file, mode="r", *a, **k):
        if writes(mode) and place.under(file):
            raise OSError(code, os.strerror(code), str(file))
        return real_open(file, mode, *a, **k)

    def fake_os_open(path, flags, *a, **k):
        if flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT) and place.under(path):
            raise OSError(code, os.strerror(code), str(path))
        return real_os_open(path, flags, *a, **k)

    def fake_mkdir(path, *a, **k):
        if place.under(path) and place.kind == "ro":
            raise OSError(code, os.strerror(code), str(path))
        return real_mkdir(path, *a, **k)

    def fake_access(path, mode, *a, **k):
        if place.kind == "ro" and mode & os.W_OK and place.under(path):
            return False
        return real_access(path, mode, *a, **k)

    class _RO:
        def __init__(self, st):
            self._st = st

        def __getattr__(self, n):
            return (self._st.f_flag | os.ST_RDONLY) if n == "f_flag" else getattr(self._st, n)

    def fake_statvfs(path):
        st = real_statvfs(path)
        return _RO(st) if place.kind == "ro" and place.under(path) else st

    monkeypatch.setattr(builtins, "open", fake_open)
    monkeypatch.setattr(io, "open", fake_open)
    monkeypatch.setattr(os, "open", fake_os_open)
    monkeypatch.setattr(os, "mkdir", fake_mkdir)
    monkeypatch.setattr(os, "access", fake_access)
    monkeypatch.setattr(os, "statvfs", fake_statvfs)


def make_place(tmp_path: Path, kind: str, monkeypatch: pytest.MonkeyPatch,
               earlier: dict[str, str] | None = None, size_kb: int = 64):
    """A full (``kind="full"``) or read-only (``"ro"``) folder holding the files
    ``earlier`` (name -> text), real if the machine allows mounting; yields a :class:`Place`
    (a generator: use with ``yield from`` in a fixture, which unmounts at the end)."""
    path = (tmp_path / kind).absolute()
    path.mkdir()
    real = CAN_MOUNT
    if real:
        subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kb}k", "tmpfs", str(path)],
                       check=True)
    try:
        for name, text in (earlier or {}).items():
            (path / name).parent.mkdir(parents=True, exist_ok=True)
            (path / name).write_text(text)
        place = Place(path, kind, real)
        if real and kind == "full":
            fd = os.open(path / "filler", os.O_WRONLY | os.O_CREAT)
            try:  # until the kernel says ENOSPC
                while True:
                    os.write(fd, b"\0" * 4096)
            except OSError as exc:
                assert exc.errno == errno.ENOSPC
            finally:
                os.close(fd)
        elif real:
            subprocess.run(["mount", "-o", "remount,ro", str(path)], check=True)
        else:
            _inject(place, monkeypatch)
        yield place
    finally:
        if real:
            monkeypatch.undo()
            subprocess.run(["umount", "-l", str(path)], capture_output=True)
