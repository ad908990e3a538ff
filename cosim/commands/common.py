"""Flag parsing shared by the sub-commands."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from cosim import paths
from cosim.commands import UsageError
from cosim.deployment import PlacementError
from cosim.limits import MAX_TIMEOUT_S
from cosim.scenario import Scenario, ScenarioError, load_scenario
from cosim.scenario.compat import REMOVED_IN, OldKeyWarning


@contextmanager
def placement_errors_as_scenario_errors(scenario: Scenario) -> Iterator[None]:
    """A density that cannot be placed is the scenario's fault: say so, with its key."""
    try:
        yield
    except PlacementError as exc:
        raise ScenarioError(scenario.source, "deployment.subnetworks", str(exc)) from None


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario YAML file (e.g. scenarios/n30.yaml)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set traffic.period_ms=4 (repeatable)")
    p.add_argument("--schemes", help="comma-separated scheme names (default: all of the scenario)")
    p.add_argument("--seed", type=int, help="seed (default: the scenario's)")


def add_batch_arg(p: argparse.ArgumentParser, what: str) -> None:
    """``--batch`` (episodes advanced together). Its default, the engine's ``DEFAULT_BATCH``,
    is looked up only when a command runs ([`batch_of`][cosim.commands.common.batch_of]): importing
    the engine to build the parser would make ``cosim --help`` slow."""
    p.add_argument("--batch", type=positive_int, default=None,
                   help=f"{what} (default: the engine's DEFAULT_BATCH, cosim.engine)")


def add_cluster_args(p: argparse.ArgumentParser, where: argparse._ActionsContainer,
                     work: str) -> None:
    """``--scheduler ADDRESS`` (in ``where``: the parser, or a group exclusive with the local
    workers' flag) and ``--timeout SECONDS``, the same for every command that runs on a Dask
    cluster ([`cosim.cluster`][cosim.cluster]); ``work`` says what the workers get."""
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help=f"run {work} on the Dask cluster of this scheduler, e.g. "
                       "tcp://10.0.0.5:8786 (docs/cluster.md)")
    p.add_argument("--timeout", type=positive_float, default=10.0, metavar="SECONDS",
                   help="how long to try to reach --scheduler and see a worker (default 10)")


def cluster_of(args: argparse.Namespace | None) -> contextlib.AbstractContextManager[Any]:
    """The Dask client of ``--scheduler`` for the whole run
    ([`cosim.cluster.connected`][cosim.cluster.connected]), or ``None`` (local processes)."""
    if args is None or not args.scheduler:
        return contextlib.nullcontext()
    from cosim.cluster import connected

    return connected(args.scheduler, args.timeout)


def batch_of(args: argparse.Namespace) -> int:
    """``--batch`` as given, else the engine's default."""
    if args.batch is not None:
        return int(args.batch)
    from cosim.engine import DEFAULT_BATCH

    return DEFAULT_BATCH


def _int_at_least(text: str, low: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if v < low:
        raise argparse.ArgumentTypeError(f"must be >= {low}, not {v}")
    return v


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: a whole number >= 0."""
    return _int_at_least(text, 0)


def note_defaults(source: str, keys: list[str]) -> None:
    """One line on stderr naming the keys a scenario left out (filled with defaults)."""
    shown = ", ".join(keys[:8]) + (f" and {len(keys) - 8} more" if len(keys) > 8 else "")
    print(f"cosim: note: {source} leaves out {shown}; using cosim's defaults "
          "(recorded in the saved scenario.yaml)", file=sys.stderr)


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0 (no nan, no inf)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, not {text}")
    return v


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario of ``args.scenario`` with ``--set`` overrides; notes filled defaults."""
    try:  # a folder, a FIFO (which would block), a symlink loop: one line naming the file
        paths.check_input_file(str(args.scenario), args.scenario)
    except paths.PathError as exc:
        raise ScenarioError(str(args.scenario), "<file>", f"cannot read: {exc.message}") from None
    with warnings.catch_warnings(record=True) as old_keys:  # the shims of cosim 0.1 files
        warnings.simplefilter("always", DeprecationWarning)
        scenario = load_scenario(args.scenario, overrides=args.overrides,
                                 on_defaults=note_defaults)
    note_old_keys(str(args.scenario), [w.message.subject for w in old_keys
                                       if isinstance(w.message, OldKeyWarning)])
    for w in old_keys:  # any other warning goes on as it came
        if not isinstance(w.message, OldKeyWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    note_first_compile()
    return scenario


def note_old_keys(source: str, keys: list[str]) -> None:
    """One line on stderr when the scenario was read through the shims for old files
    ([`cosim.scenario.compat`][cosim.scenario.compat]): they end, ``cosim migrate`` rewrites it."""
    if keys:
        print(f"cosim: note: {source} is written the old way ({'; '.join(keys)}), read only "
              f"until cosim {REMOVED_IN}; `cosim migrate {source} --in-place` rewrites it",
              file=sys.stderr)


def note_first_compile() -> None:
    """One line on a terminal's stderr when the kernels are about to be compiled (no numba
    cache yet: the first run after an install or an edit), so ~10 s of silence is explained."""
    from cosim import kernels

    if kernels.COLD and sys.stderr is not None and sys.stderr.isatty():
        print("cosim: compiling the engine's kernels (the first run after an install or an "
              "edit, about 10 s; later runs load them from the cache)", file=sys.stderr,
              flush=True)
        kernels.COLD = False


def check_output_dir(flag: str, path: Path) -> None:
    """Refuse (one line) a folder that exists or cannot be created
    ([`cosim.paths.check_output_dir`][cosim.paths.check_output_dir])."""
    paths.check_output_dir(flag, path)


def check_output_file(flag: str, path: Path) -> None:
    """Refuse (one line) a file that exists, is a folder, or cannot be created
    ([`cosim.paths.check_output_file`][cosim.paths.check_output_file])."""
    paths.check_output_file(flag, path)


def check_study_dir(flag: str, path: Path) -> None:
    """Refuse (one line) a study folder that is a file or cannot be created (it may exist)."""
    paths.check_output_dir(flag, path, exist_ok=True)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (no nan, no inf), at most
    [`cosim.limits.MAX_TIMEOUT_S`][cosim.limits.MAX_TIMEOUT_S] (e.g. ``--timeout``)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, not {text}")
    if v > MAX_TIMEOUT_S:
        raise argparse.ArgumentTypeError(f"{text} is beyond cosim's limit of {MAX_TIMEOUT_S:g}")
    return v


def selected_schemes(scenario: Scenario, names: str | None) -> list[str]:
    """The ``--schemes`` list (all of the scenario's when not given), checked: known names,
    none twice, at least one."""
    if names is None:
        return [s.name for s in scenario.schemes]
    picked = [n.strip() for n in names.split(",") if n.strip()]
    if not picked:
        raise UsageError("--schemes: give at least one scheme name")
    twice = sorted({n for n in picked if picked.count(n) > 1})
    if twice:
        raise UsageError(f"--schemes: {', '.join(twice)} given more than once")
    for n in picked:
        try:
            scenario.scheme(n)
        except ScenarioError as exc:
            raise UsageError(f"--schemes: {exc.message}") from None
    return picked


def check_seed(seed: int | None) -> None:
    if seed is not None and seed < 0:
        raise UsageError(f"--seed: must be >= 0, not {seed}")


def batch_sizes(text: str) -> list[int]:
    """``--episodes 1,20,100`` of the bench commands: distinct batch sizes, each >= 1."""
    try:
        out = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of whole "
                                         "numbers") from None
    if not out or min(out) < 1:
        raise argparse.ArgumentTypeError("episode counts must be >= 1")
    twice = sorted({v for v in out if out.count(v) > 1})
    if twice:
        raise argparse.ArgumentTypeError(f"{', '.join(map(str, twice))} given more than once")
    return out
