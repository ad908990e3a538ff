"""``cosim run``: simulate the scenario's schemes and print a Table II for its density.

The episode batches run in ``--jobs`` local worker processes, or on the workers of a Dask
cluster (``--scheduler tcp://host:port``, [`cosim.cluster`][cosim.cluster]) with the same numbers
bit for bit: an episode is a function of (scenario, seed, episode) only.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cosim.cluster import check_address
from cosim.commands import UsageError
from cosim.commands.common import (
    add_batch_arg,
    add_cluster_args,
    add_scenario_args,
    batch_of,
    check_output_dir,
    check_output_file,
    check_seed,
    cluster_of,
    placement_errors_as_scenario_errors,
    positive_int,
    scenario_from_args,
    selected_schemes,
)
from cosim.errors import (
    EXIT_INPUT,
    MACHINE_ERRNOS,
    LimitError,
    SchemeFailure,
    WriteError,
    machine_cause,
    note_kept,
)
from cosim.limits import check_batch
from cosim.paper import comparable_paper_p99
from cosim.paths import writing
from cosim.progress import progress
from cosim.scenario import Scenario, ScenarioError, check_limits
from cosim.workers import effective_jobs

if TYPE_CHECKING:  # pragma: no cover
    from cosim.recording import RecordingInfo
from cosim.table import class_rows, format_table


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser], name: str) -> None:
    p = sub.add_parser(name, help="simulate a scenario and print its Table II",
                       description=__doc__)
    add_scenario_args(p)
    p.add_argument("--episodes", type=positive_int, help="episodes (default: the scenario's)")
    p.add_argument("--out", type=Path,
                   help="run directory (default: runs/<scenario>-<date>-<time>-<8 hex>)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=positive_int, default=None,
                       help="worker processes (default: one per available CPU)")
    add_cluster_args(p, where, "the episode batches")
    add_batch_arg(p, "episodes advanced together per process")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--record", type=Path, metavar="FILE.rrd",
                   help="also write a Rerun recording of the first episodes of every scheme "
                   "(open it with `cosim view FILE.rrd`)")
    p.add_argument("--record-episodes", type=positive_int, metavar="K",
                   help="episodes 0..K-1 of each scheme go into the recording (default 1)")
    p.add_argument("--compare", type=Path, metavar="RUN",
                   help="a saved run (e.g. results/n30) to set each scheme's p99 and fallen "
                   "share beside, with a note when it was made with other libraries")
    p.add_argument("--check", action="store_true",
                   help="validate the scenario and the flags, say which radio medium it uses "
                        "and why and how much memory a batch takes; simulate and write nothing")
    p.set_defaults(func=main)


def check_lines(scenario: Scenario, batch: int, episodes: int) -> list[str]:
    """What ``run --check`` prints: the medium the scenario uses and why
    ([`cosim.sizing.medium_choice`][cosim.sizing.medium_choice]), the links each
    receiver sums, how moving lists are refreshed, the memory of one batch
    ([`cosim.limits.batch_bytes`][cosim.limits.batch_bytes]) and the link-steps of the run."""
    from cosim.limits import batch_bytes
    from cosim.sizing import medium_choice, slots

    medium, why = medium_choice(scenario)
    n = scenario.deployment.subnetworks
    links = slots(scenario) if medium == "sparse" else n
    held = min(batch, episodes)
    moving = []
    mob = scenario.deployment.mobility
    if medium == "sparse" and mob.moving:  # the moving lists' refresh (cosim/moving_lists.py)
        from cosim.moving_lists import STEEPEST_DB_PER_DECADE, refresh_updates
        from cosim.radio import noise_power_mw

        radio = scenario.radio
        r = refresh_updates(scenario, noise_power_mw(radio.subband_hz, radio.noise_figure_db,
                                                     radio.temperature_k))
        moving = [f"moving: the kept links' gains follow the positions every {mob.update_ms} ms;"
                  f" the lists and the dropped sums are chosen again every {r.interval_ms} ms "
                  f"({r.updates} updates: 2 v T <= {r.closing_m:.3g} m = R tanh("
                  f"{radio.interference.refresh_margin_db:g} dB ln 10 / (2 x "
                  f"{STEEPEST_DB_PER_DECADE:g} dB)), R = {r.list_radius_m:.3g} m the lists' "
                  f"radius at {mob.speed_mps:g} m/s)"]
    return [f"{scenario.name}: N = {n}, {episodes} episodes x {scenario.horizon_steps} steps",
            f"medium: {medium} ({why}); each receiver sums {links} links"
            + (f" (the rest as a background, cutoff "
               f"{scenario.radio.interference.cutoff_db:g} dB)" if medium == "sparse" else ""),
            *moving,
            f"memory: a batch of {held} episodes needs about "
            f"{batch_bytes(scenario, held) / 1e6:,.0f} MB",
            f"work: {float(episodes) * scenario.horizon_steps * n * links:.3g} link-steps; "
            "nothing simulated or written (--check)"]


def scheme_lines(schemes: list[str], refused: list[tuple[str, ScenarioError]]) -> list[str]:
    """What ``run --check`` says of the schemes: those that will run on the scenario's radio
    and medium, and each refused one (name, its one line; the run would exit 2 on the first)."""
    bad = {name for name, _ in refused}
    runs = [s for s in schemes if s not in bad]
    whys = [f"refused: {name}: {exc}" for name, exc in refused]
    return [f"schemes that will run ({len(runs)} of {len(schemes)}): "
            + (", ".join(runs) or "none"), *whys]


def failure_log(out: Path, exc: SchemeFailure) -> Path | str:
    """Write a scheme's traceback to ``<out>.failed.log`` beside the run folder that was not
    made; the path, or why it could not be written."""
    log = out.with_name(out.name + ".failed.log")
    try:
        log.parent.mkdir(parents=True, exist_ok=True)
        log.write_text(exc.details or exc.message)
    except OSError as err:
        return f"not written: {err.strerror}"
    return log


def read_compared(run: Path | None) -> dict[str, Any] | None:
    """The ``summary.json`` of ``--compare RUN``; [`UsageError`][cosim.commands.UsageError] if it
    cannot be read."""
    if run is None:
        return None
    path = run / "summary.json" if run.is_dir() else run
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else "not a cosim summary.json"
        raise UsageError(f"--compare: cannot read {path}: {reason}") from None
    if not isinstance(data, dict) or not isinstance(data.get("schemes"), list):
        raise UsageError(f"--compare: {path} is not a cosim summary.json (no schemes)")
    from cosim.results import upgraded_summary  # a run saved with older field names

    data["schemes"] = [upgraded_summary(r) if isinstance(r, dict) else r
                       for r in data["schemes"]]
    return data


def comparison_lines(rows: list[dict[str, Any]], compared: dict[str, Any], run: Path) -> list[str]:
    """Each scheme's p99 and fallen share beside the compared run's, and one line on the
    libraries when they differ (docs/reproducibility.md)."""
    from cosim.provenance import differences

    theirs = {r.get("scheme"): r for r in compared["schemes"] if isinstance(r, dict)}
    out = [f"against {run}:"]
    for row in rows:
        other = theirs.get(row["scheme"])
        if other is None:
            out.append(f"  {row['scheme']:>16}: not in {run}")
            continue
        out.append(f"  {row['scheme']:>16}: p99 {row['p99_mean_lqr']:.4g} (there "
                   f"{other.get('p99_mean_lqr', float('nan')):.4g}), fallen "
                   f"{row['fallen_share']:.2%} ({other.get('fallen_share', float('nan')):.2%})")
    recorded = compared.get("made_with")
    if recorded is None:
        out.append(f"note: {run} does not record the libraries it was made with; expect its "
                   "statistics within their Monte Carlo error, not its numbers bit for bit")
    elif changed := differences(recorded):
        libraries = differences(recorded, groups=("python", "packages"))
        how = ("reinstall its versions (constraints/results.txt) for those" if libraries else
               "the BLAS kernel follows the processor")
        out.append(f"note: {run} was made with other libraries ({', '.join(changed)}); expect "
                   f"its statistics within their Monte Carlo error, not its numbers bit for "
                   f"bit ({how}; docs/reproducibility.md)")
    return out


def check_record_args(args: argparse.Namespace, episodes: int) -> int:
    """Validate ``--record``/``--record-episodes``; the number of episodes to record."""
    if args.record is None:
        if args.record_episodes is not None:
            raise UsageError("--record-episodes: give --record FILE.rrd as well")
        return 0
    if args.record.suffix != ".rrd":
        raise UsageError(f"--record: {args.record} should end in .rrd")
    check_output_file("--record", args.record)
    k = args.record_episodes or 1
    if k > episodes:
        raise UsageError(f"--record-episodes: {k} is more than the {episodes} episodes run")
    return k


def write_recording(path: Path, scenario: Scenario, schemes: list[str], episodes: int, seed: int,
                    args: argparse.Namespace) -> RecordingInfo:
    """Record episodes 0..episodes-1 of each scheme
    ([`cosim.recording.record_schemes`][cosim.recording.record_schemes])."""
    from cosim.recording import record_schemes

    return record_schemes(path, scenario, schemes, episodes, seed, args.batch,
                          show=not args.no_progress)


def cluster_batch(client: Any, batch: int, episodes: int, given: bool) -> int:
    """The batch size on a cluster: ``--batch`` when given, else the default made small enough
    that every worker thread gets a batch of each scheme (the numbers do not depend on it);
    says on stderr where the batches go."""
    from cosim.cluster import workers_of

    workers = workers_of(client)
    if not given:
        batch = max(1, min(batch, -(-episodes // workers)))
    print(f"cosim: note: batches of {batch} episodes on {workers} Dask worker thread(s) at "
          f"{client.scheduler.address}", file=sys.stderr)
    return batch


def workers_made_with(client: Any) -> list[dict[str, Any]]:
    """What each worker of the cluster was made with
    ([`cosim.provenance.made_with`][cosim.provenance.made_with]), each distinct one once."""
    from cosim.provenance import made_with

    distinct: list[dict[str, Any]] = []
    for record in client.run(made_with).values():
        if record not in distinct:
            distinct.append(record)
    return distinct


def main(args: argparse.Namespace) -> int:
    from cosim.engine import check_runnable, simulate
    from cosim.rundir import OutputError, atomic_dir, fresh_run_dir, write_json, write_run

    batch_given = args.batch is not None
    args.batch = batch_of(args)
    scenario = scenario_from_args(args)
    check_seed(args.seed)
    schemes = selected_schemes(scenario, args.schemes)
    refused: list[tuple[str, ScenarioError]] = []
    for name in schemes:  # before any simulation: every scheme fits the radio
        try:
            check_runnable(scenario, scenario.scheme(name))
        except ScenarioError as exc:
            if not args.check:
                raise
            refused.append((name, exc))  # --check tells them all
    episodes = args.episodes or scenario.episodes
    seed = scenario.seed if args.seed is None else args.seed
    # what was run, as the saved scenario.yaml records it (reloading it gives these numbers)
    scenario = dataclasses.replace(scenario, seed=seed, episodes=episodes)
    try:
        check_limits(scenario)
    except LimitError as exc:  # --episodes beyond the limits: name the flag
        raise LimitError("--episodes", "", exc.message) from None
    check_batch("--batch", args.batch, episodes, scenario)
    if args.check:
        print("\n".join(check_lines(scenario, args.batch, episodes)
                        + scheme_lines(schemes, refused)))
        return EXIT_INPUT if refused else 0
    out = args.out or fresh_run_dir(Path("runs"), scenario.name)
    check_output_dir("--out", out)
    record_episodes = check_record_args(args, episodes)
    compared = read_compared(args.compare)
    jobs = 1 if args.scheduler else effective_jobs(args.jobs)
    if args.scheduler:
        check_address(args.scheduler)  # before anything runs
    results = []
    rc = 0
    try:
        with placement_errors_as_scenario_errors(scenario), atomic_dir(out) as tmp, \
                cluster_of(args) as client:
            if client is not None:
                args.batch = cluster_batch(client, args.batch, episodes, batch_given)
            for name in schemes:
                with progress(episodes, f"{name:>16}", "ep", show=not args.no_progress,
                              bar_format="{l_bar}{bar}| {n:.1f}/{total} "
                              "[{elapsed}<{remaining}]") as bar:
                    res = simulate(scenario, name, episodes=episodes, seed=seed, jobs=jobs,
                                   batch_size=args.batch, progress=bar.update, client=client)
                results.append(res)
            extra: dict[str, Any] = {"seed": seed, "episodes": episodes}
            if client is not None:  # the installations that computed the batches
                extra["workers_made_with"] = workers_made_with(client)
            with writing("--out", out, kept="nothing saved; earlier runs are untouched"):
                write_run(tmp, scenario, results, extra=extra)
    except SchemeFailure as exc:  # nothing of the run saved; the traceback beside it
        raise SchemeFailure(f"{exc.message}; nothing saved (traceback: "
                            f"{failure_log(out, exc)})", exc.details) from None
    except OutputError as exc:
        if exc.errno in MACHINE_ERRNOS:  # the disk, not the path, refused
            raise WriteError("--out", out, os.strerror(exc.errno),
                             "nothing saved; earlier runs are untouched") from None
        if exc.saved_in is None:
            raise UsageError(f"--out: {exc}") from None
        print(f"cosim: error: --out: {exc}", file=sys.stderr)  # simulated and kept
        out, rc = exc.saved_in, 1
    except KeyboardInterrupt as exc:
        note_kept(exc, f"run cancelled after {len(results)} of {len(schemes)} schemes; "
                  f"nothing saved ({out} is written only when complete)")
        raise
    rows = [r.summary() for r in results]
    title = (f"{scenario.name}: N = {scenario.deployment.subnetworks}, {episodes} episodes x "
             f"{scenario.horizon_steps} steps, seed {seed}")
    paper, note = comparable_paper_p99(scenario)
    print(format_table(rows, title, paper=paper))
    if note:
        print(f"({note})")
    per_class = class_rows(results)
    if per_class:
        print("\n" + format_table(per_class, "per subnetwork class"))
    if compared is not None:
        print("\n".join(comparison_lines(rows, compared, args.compare)))
    print(f"\nsaved to {out}", flush=True)
    if args.record is None:
        return rc
    try:  # after the run is safely saved: a failure here loses nothing
        with placement_errors_as_scenario_errors(scenario):
            info = write_recording(args.record, scenario, schemes, record_episodes, seed, args)
    except KeyboardInterrupt as exc:
        note_kept(exc, f"the run is saved in {out}; no recording written")
        raise
    except Exception as exc:  # noqa: BLE001 - any failure of the recording keeps the run
        reason = machine_cause(exc, args.record)
        if reason is None and not isinstance(exc, ValueError):
            raise
        reason = reason or str(exc).splitlines()[0]
        print(f"cosim: error: --record: cannot write {args.record}: {reason}; the run is "
              f"saved in {out}", file=sys.stderr)
        return 1
    summary = out / "summary.json"
    data = json.loads(summary.read_text())
    data["recording"] = {"file": str(args.record), "episodes": record_episodes}
    write_json(summary, data)
    print(f"recorded {len(info.recorded)} episode(s) to {info.path} "
          f"({info.seconds:.1f} s); open it with: cosim view {info.path}")
    return rc
