"""Replay the CLI invocations that once failed (bad flags, odd paths, full and read-only
places, signals) and count how many are handled.

Not a pytest module (its cases are in tests/test_faults*.py); run it by hand after a change
of the CLI's boundary or of the sweep command::

    python tests/replay_faults.py            # prints one line per case and the tally

Each case runs ``cosim`` in a fresh folder (full and read-only places are small tmpfs mounts,
so it needs root on Linux; without, those cases are reported as not tried) and is *handled*
when the exit code is the documented one (2 bad input, 74 a fault of the machine, 128+n a
signal), stderr is one line without a traceback, and the case's own check of the folders
holds (nothing escaped, nothing partial, earlier results unchanged).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
N30 = str(ROOT / "scenarios" / "n30.yaml")
COSIM = [sys.executable, "-m", "cosim.cli"]
T = ["--set", "deployment.subnetworks=3", "--set", "horizon_steps=20", "--set", "episodes=2"]
TUNE = ["--trials", "1", "--episodes", "1", "--startup-trials", "1", "--validation-episodes",
        "0", "--jobs", "1", "--no-progress"]
Q_NEG = "plant.Q=[[-1,0,0,0],[0,-1,0,0],[0,0,-1,0],[0,0,0,-1]]"
Q_ASYM = "plant.Q=[[1,2,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"
B_ZERO = "plant.B_c=[[0],[0],[0],[0]]"
A_HUGE = "plant.A_c=[[1.0e+300,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"
SPEC = f"scenario: {N30}\nschemes: [fixed]\nepisodes: 2\nset: {{horizon_steps: 20}}\n" \
       "grid: {deployment.subnetworks: [3]}\n"


@dataclass
class Case:
    kind: str
    what: str
    argv: list[str]
    codes: tuple[int, ...] = (2,)
    setup: Callable[[Path], None] | None = None
    check: Callable[[Path], bool] | None = None
    stdout: str | None = None  # "/dev/full"
    signal_after: str | None = None  # a file whose appearance triggers the signal
    sig: int = 0
    needs_mount: bool = False
    env: dict[str, str] = field(default_factory=dict)


def digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file() and ".tmp-" not in p.name and "filler" not in p.name:
            h.update(str(p.relative_to(folder)).encode() + p.read_bytes())
    return h.hexdigest()


def mount(path: Path, ro: bool = False) -> None:
    path.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(path)], check=True)
    if ro:
        (path / "old").mkdir()
        (path / "old" / "keep").write_text("earlier")
        subprocess.run(["mount", "-o", "remount,ro", str(path)], check=True)
    else:
        (path / "old").mkdir()
        (path / "old" / "keep").write_text("earlier")
        fd = os.open(path / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            while True:
                os.write(fd, b"\0" * 4096)
        except OSError:
            pass
        finally:
            os.close(fd)


def prepared_run(d: Path) -> None:
    subprocess.run([*COSIM, "run", N30, *T, "--no-progress", "--out", str(d / "done")],
                   check=True, capture_output=True)


def prepared_study(d: Path) -> None:
    subprocess.run([*COSIM, "tune", N30, *T, *TUNE, "--out", str(d / "st")], check=True,
                   capture_output=True)


def spec(d: Path) -> None:
    (d / "s.yaml").write_text(SPEC)


def nothing_but(*names: str) -> Callable[[Path], bool]:
    return lambda d: sorted(p.name for p in d.iterdir()) == sorted(names)


def cases() -> list[Case]:
    out: list[Case] = []
    lqr = {"Q negative definite": Q_NEG, "Q asymmetric": Q_ASYM, "B_c zeros": B_ZERO,
           "A_c 1e300": A_HUGE}
    for what, ov in lqr.items():
        out += [Case("1 LQR", f"run, {what}", ["run", N30, *T, "--set", ov],
                     check=nothing_but()),
                Case("1 LQR", f"run --jobs 2, {what}", ["run", N30, *T, "--set", ov, "--jobs",
                                                        "2"], check=nothing_but()),
                Case("1 LQR", f"tune, {what}", ["tune", N30, *T, "--set", ov, *TUNE],
                     check=nothing_but()),
                Case("1 LQR", f"sweep, {what}", ["sweep", "s.yaml", "--set", ov, "--workers",
                                                 "1", "--no-progress"], setup=spec,
                     check=nothing_but("s.yaml"))]
    for what, name in {"..": "../../escaped", "absolute": "/tmp/cosim-escaped",
                       "NUL": '"a\\0b"', "300 chars": "a" * 300}.items():
        for cmd, extra in (("run", []), ("tune", TUNE)):
            out.append(Case("2 paths", f"{cmd} name {what}", [cmd, N30, *T, "--set",
                                                              f"name={name}", *extra],
                            check=lambda d: not any(d.iterdir()) and
                            not Path("/tmp/cosim-escaped").exists()))
    out.append(Case("2 paths", "tune --study ../../../x", ["tune", N30, *T, *TUNE, "--study",
                                                           "../../../x"], check=nothing_but()))
    st_digest: dict[str, str] = {}

    def study_and_digest(d: Path) -> None:
        prepared_study(d)
        st_digest["st"] = digest(d / "st")

    out += [
        Case("3 tuning", "tune, another setup into an existing study folder",
             ["tune", N30, *T, *TUNE, "--set", "traffic.period_ms=4", "--out", "st"],
             setup=study_and_digest, check=lambda d: digest(d / "st") == st_digest["st"]),
        Case("3 tuning", "tune, refused --storage", ["tune", N30, *T, *TUNE, "--out", "o",
                                                     "--storage", "sqlite:////nonexistent/x.db"],
             check=nothing_but()),
        Case("3 tuning", "tune --k-range 0 inf", ["tune", N30, *T, *TUNE, "--k-range", "0",
                                                  "inf"], check=nothing_but()),
    ]
    def full_ok(d: Path) -> bool:
        return (not any(p.name.startswith(".") for p in (d / "full").iterdir())
                and (d / "full/old/keep").read_text() == "earlier")

    out += [
        Case("4 full disk", "run --out full", ["run", N30, *T, "--no-progress", "--out",
                                               "full/r"], (74,), setup=lambda d: mount(
                                                   d / "full"), check=full_ok, needs_mount=True),
        Case("4 full disk", "tune --out full (no partial study.db)",
             ["tune", N30, *T, *TUNE, "--out", "full/st"], (74,),
             setup=lambda d: mount(d / "full"),
             check=lambda d: full_ok(d) and not (d / "full/st").exists(), needs_mount=True),
        Case("4 full disk", "sweep --out full", ["sweep", "s.yaml", "--workers", "1",
                                                 "--no-progress", "--out", "full/sw"], (74,),
             setup=lambda d: (spec(d), mount(d / "full")), check=full_ok, needs_mount=True),
        Case("4 full disk", "plot --out full", ["plot", "done", "--out", "full/figs"], (74,),
             setup=lambda d: (prepared_run(d), mount(d / "full")),
             check=lambda d: full_ok(d) and not (d / "full/figs").exists(), needs_mount=True),
        Case("4 full disk", "tune-report --csv full", ["tune-report", "st", "--csv",
                                                       "full/t.csv"], (74,),
             setup=lambda d: (prepared_study(d), mount(d / "full")), check=full_ok,
             needs_mount=True),
        Case("4 full disk", "run --record full (run kept, exit 1)",
             ["run", N30, *T, "--no-progress", "--out", "r", "--record", "full/x.rrd"], (1,),
             setup=lambda d: mount(d / "full"),
             check=lambda d: full_ok(d) and (d / "r/summary.json").is_file(), needs_mount=True),
    ]
    def ro_ok(d: Path) -> bool:
        return ((d / "ro/old/keep").read_text() == "earlier"
                and sorted(p.name for p in (d / "ro").iterdir()) == ["old"])

    def ro_run(d: Path) -> None:
        (d / "ro").mkdir()
        subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(d / "ro")],
                       check=True)
        subprocess.run([*COSIM, "run", N30, *T, "--no-progress", "--out", str(d / "ro/run")],
                       check=True, capture_output=True)
        subprocess.run(["mount", "-o", "remount,ro", str(d / "ro")], check=True)

    out += [
        Case("4 read-only", "sweep --out read-only", ["sweep", "s.yaml", "--workers", "1",
                                                      "--no-progress", "--out", "ro/sw"],
             (2, 74), setup=lambda d: (spec(d), mount(d / "ro", ro=True)), check=ro_ok,
             needs_mount=True),
        Case("4 read-only", "sweep default runs/ read-only",
             ["sweep", "s.yaml", "--workers", "1", "--no-progress"], (2, 74),
             setup=lambda d: (spec(d), mount(d / "runs", ro=True)),
             check=lambda d: (d / "runs/old/keep").read_text() == "earlier", needs_mount=True),
        Case("4 read-only", "plot --out read-only", ["plot", "done", "--out", "ro/figs"],
             (2, 74), setup=lambda d: (prepared_run(d), mount(d / "ro", ro=True)),
             check=ro_ok, needs_mount=True),
        Case("4 read-only", "plot default figures/ read-only", ["plot", "ro/run"], (2, 74),
             setup=ro_run, check=lambda d: not (d / "ro/run/figures").exists(),
             needs_mount=True),
        Case("4 read-only", "tune-report --csv read-only", ["tune-report", "st", "--csv",
                                                            "ro/t.csv"], (2, 74),
             setup=lambda d: (prepared_study(d), mount(d / "ro", ro=True)), check=ro_ok,
             needs_mount=True),
        Case("4 output stream", "run > /dev/full", ["run", N30, *T, "--no-progress", "--out",
                                                    "r"], (74,), stdout="/dev/full",
             check=lambda d: (d / "r/summary.json").is_file()),
        Case("4 output stream", "rates > /dev/full", ["rates", N30, *T, "--episodes", "2"],
             (74,), stdout="/dev/full"),
        Case("4 output stream", "tune-report > /dev/full", ["tune-report", "st"], (74,),
             setup=prepared_study, stdout="/dev/full"),
    ]
    out += [
        Case("5 signals", "sweep SIGTERM while Dask starts", ["sweep", "s.yaml", "--workers",
                                                              "2", "--no-progress", "--out",
                                                              "sw"], (143,), setup=spec,
             signal_after="handlers", sig=signal.SIGTERM),
        Case("5 signals", "sweep SIGINT while Dask starts", ["sweep", "s.yaml", "--workers",
                                                             "2", "--no-progress", "--out",
                                                             "sw"], (130,), setup=spec,
             signal_after="handlers", sig=signal.SIGINT),
    ]
    tr_bad = {"binary chosen.yaml": b"\x94\xff\x00" * 100,
              "truncated chosen.yaml": b"study: x\npolicy: [1, 2\n"}
    for what, data in tr_bad.items():
        def mk(d: Path, data: bytes = data) -> None:
            (d / "s").mkdir()
            (d / "s/chosen.yaml").write_bytes(data)
        out.append(Case("6 inputs", f"tune-report {what}", ["tune-report", "s"], setup=mk))
    out += [
        Case("6 inputs", "tune-report a file as DIR", ["tune-report", "f"],
             setup=lambda d: (d / "f").write_text("x")),
        Case("6 inputs", "tune-report --csv a folder", ["tune-report", "st", "--csv", "st"],
             setup=prepared_study),
        Case("6 inputs", "tune-report --csv under a missing folder",
             ["tune-report", "st", "--csv", "no/t.csv"], setup=prepared_study,
             check=lambda d: not (d / "no").exists()),
        Case("6 inputs", "tune-report --csv under a file",
             ["tune-report", "st", "--csv", "st/chosen.yaml/t.csv"], setup=prepared_study),
        Case("6 inputs", "plot --out under a file", ["plot", "done", "--out",
                                                     "done/summary.json/x"],
             setup=prepared_run),
        Case("6 inputs", "view --web same port twice",
             ["view", "x.rrd", "--web", "--port", "9876", "--grpc-port", "9876"],
             setup=lambda d: subprocess.run([*COSIM, "run", N30, *T, "--no-progress", "--out",
                                             str(d / "r"), "--record", str(d / "x.rrd")],
                                            check=True, capture_output=True)),
        Case("6 inputs", "view --web port in use", ["view", "x.rrd", "--web", "--port", "PORT"],
             (74,), setup=lambda d: subprocess.run(
                 [*COSIM, "run", N30, *T, "--no-progress", "--out", str(d / "r"), "--record",
                  str(d / "x.rrd")], check=True, capture_output=True)),
        Case("6 inputs", "rates --episodes 10**12", ["rates", N30, *T, "--episodes",
                                                     str(10**12)]),
        Case("6 inputs", "bench --episodes 10**9", ["bench", N30, *T, "--no-compile",
                                                    "--episodes", str(10**9)]),
        Case("6 inputs", "rates repeated scheme", ["rates", N30, *T, "--schemes", "cica,cica"]),
        Case("6 inputs", "bench repeated scheme", ["bench", N30, *T, "--no-compile",
                                                   "--schemes", "fixed,fixed"]),
        Case("6 inputs", "binary sweep spec", ["sweep", "b.yaml"],
             setup=lambda d: (d / "b.yaml").write_bytes(b"\x94\xff" * 500)),
        Case("6 inputs", "unbounded sweep spec", ["sweep", "big.yaml"],
             setup=lambda d: (d / "big.yaml").write_text(SPEC + "#" * 2_000_000)),
        Case("6 inputs", "sweep --timeout nan", ["sweep", "s.yaml", "--timeout", "nan"],
             setup=spec),
        Case("6 inputs", "sweep --timeout inf", ["sweep", "s.yaml", "--timeout", "inf"],
             setup=spec),
    ]
    return out


def _handlers_installed(pid: int) -> bool:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) & (1 << (signal.SIGTERM - 1)))
    except OSError:
        pass
    return False


def _children(pid: int) -> list[str]:
    try:
        return [k for t in os.listdir(f"/proc/{pid}/task")
                for k in Path(f"/proc/{pid}/task/{t}/children").read_text().split()]
    except OSError:
        return []


def run_case(c: Case, can_mount: bool) -> tuple[bool | None, str]:
    if c.needs_mount and not can_mount:
        return None, "needs mount"
    d = Path(tempfile.mkdtemp(prefix="cosim-i19-"))
    held = None
    try:
        if c.setup:
            c.setup(d)
        argv = list(c.argv)
        if "PORT" in argv:
            import socket

            held = socket.socket()
            held.bind(("0.0.0.0", 0))
            held.listen()
            argv[argv.index("PORT")] = str(held.getsockname()[1])
        stdout = open(c.stdout, "w") if c.stdout else subprocess.DEVNULL
        proc = subprocess.Popen([*COSIM, *argv], cwd=d, stdout=stdout, stderr=subprocess.PIPE,
                                text=True, env={**os.environ, **c.env})
        if c.sig:
            end = time.monotonic() + 60
            while not _handlers_installed(proc.pid) and time.monotonic() < end:
                time.sleep(0.02)
            # "while Dask starts": its first worker process is up
            while time.monotonic() < end and not _children(proc.pid):
                time.sleep(0.02)
            proc.send_signal(c.sig)
        try:
            _, err = proc.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            proc.kill()
            return False, "timed out"
        err = err.strip()
        ok = proc.returncode in c.codes and len(err.splitlines()) == 1 and "Traceback" not in err
        if ok and c.check is not None:
            ok = bool(c.check(d))
        return ok, f"rc={proc.returncode} {err.splitlines()[-1][:110] if err else ''}"
    finally:
        if held is not None:
            held.close()
        for m in ("full", "ro", "runs"):
            if (d / m).is_mount():
                subprocess.run(["umount", "-l", str(d / m)], capture_output=True)
        shutil.rmtree(d, ignore_errors=True)
        shutil.rmtree("/tmp/cosim-escaped", ignore_errors=True)


def main() -> int:
    can_mount = os.geteuid() == 0 and sys.platform.startswith("linux")
    tally: Counter[tuple[str, str]] = Counter()
    for c in cases():
        ok, note = run_case(c, can_mount)
        state = {True: "handled", False: "FAILED", None: "not tried"}[ok]
        tally[(c.kind, state)] += 1
        print(f"{state:>9}  {c.kind:<16} {c.what:<48} {note}", flush=True)
    kinds = sorted({k for k, _ in tally})
    print()
    for k in kinds:
        tried = tally[(k, "handled")] + tally[(k, "FAILED")]
        print(f"{k:<16} tried {tried:3d}  handled {tally[(k, 'handled')]:3d}")
    tried = sum(v for (_, s), v in tally.items() if s != "not tried")
    handled = sum(v for (_, s), v in tally.items() if s == "handled")
    print(f"{'total':<16} tried {tried:3d}  handled {handled:3d}")
    return 0 if tried == handled else 1


if __name__ == "__main__":
    sys.exit(main())
