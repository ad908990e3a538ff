"""Rerun recordings of traced episodes: pole angles, powers and the factory layout.

One ``.rrd`` file holds, for every recorded scheme and episode, on the ``sim_time`` timeline
(a duration timeline; trace step j is at j ms, the engine's 1 ms clock):

* ``<scheme>/ep<e>/subnet/<nn>/{theta, x, force, eta, backlog_bits}``: one row per step;
* ``<scheme>/ep<e>/subnet/<nn>/{power_dbm, sinr_db}``: one row per TTI in which subnetwork
  ``nn`` transmits (a silent TTI has no power and no SINR, so it has no row);
* ``<scheme>/ep<e>/subnet/<nn>/{aoi_controller_ms, aoi_actuator_ms}``: the ages of information
  at every step; ``downlink_sinr_db`` (the downlink over the air) one row per command sent;
* ``<scheme>/ep<e>/layout/...``: the factory area, the access points, the sensors and the
  subnetwork circles as static 2D geometry; the colours of the circles (the power of the
  subnetwork's latest transmission) and of the sensors (the power in this TTI, grey when
  silent) change over time;
* ``<scheme>/ep<e>/mean_lqr``: a static markdown table of the per-plant mean LQR cost;
* ``about``: what the recording holds, and the power colour scale.

A hall of more than 100 subnetworks is recorded as one map instead
([`cosim.hall_recording`][cosim.hall_recording]).

Everything time-varying is sent with Rerun's columnar API (``rerun.send_columns``), one
call per entity and episode, never a log call per step. The default blueprint
([`viz.blueprint.default_blueprint`][viz.blueprint.default_blueprint]) is embedded in the file.

Rerun is imported lazily, so runs that do not record never pay for it.
"""

from __future__ import annotations

import os
import uuid
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from time import perf_counter
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.atomic import atomic_path
from cosim.entities import TIMELINE, entity_path
from cosim.entities import time_column as _time
from cosim.errors import UsageError
from cosim.palette import held_mask, power_colours, subband_colours
from cosim.progress import progress
from cosim.radio import mw_to_dbm
from cosim.results import SimulationResult
from cosim.scenario import Scenario

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr

APPLICATION_ID = "cosim"

DENSE: dict[str, str] = {"theta": "theta", "x": "x", "force": "force", "eta": "eta",
                         "backlog_bits": "backlog"}
"""Entity leaf -> [`Trace`][cosim.results.Trace] field, logged at every step."""

def dense_series(tr: Any) -> dict[str, np.ndarray]:
    """Entity leaf -> [episode, step, plant] values logged at every step: for the cart-pole
    [`DENSE`][cosim.recording.DENSE]; for any other plant each state by its name, each input (``u``,
    or ``u0``, ``u1``, ... with several), the cost and the backlog."""
    if {"x", "theta"} <= set(tr.state_names) and tr.inputs.shape[2] == 1:
        return {leaf: getattr(tr, field) for leaf, field in DENSE.items()}
    out = {name: tr.states[:, :, k] for k, name in enumerate(tr.state_names)}
    m = tr.inputs.shape[2]
    out.update({("u" if m == 1 else f"u{j}"): tr.inputs[:, :, j] for j in range(m)})
    out.update({"eta": tr.eta, "backlog_bits": tr.backlog})
    return out


def styled_state(tr: Any) -> str:
    """The state plotted per subnetwork in the blueprint: the pole angle, or the first."""
    return "theta" if "theta" in tr.state_names else tr.state_names[0]


AOI: dict[str, str] = {"aoi_controller_ms": "aoi_controller_ms",
                       "aoi_actuator_ms": "aoi_actuator_ms"}
"""Entity leaf -> [`Trace`][cosim.results.Trace] field of the ages of information, every step."""

SPARSE: tuple[str, ...] = ("power_dbm", "sinr_db")
"""Entity leaves logged only in the TTIs where the subnetwork transmits."""

STYLED: tuple[str, ...] = ("theta", "power_dbm")
"""Leaves given a static per-subnetwork colour and name (the others keep Rerun's defaults)."""

UNITS: dict[str, str] = {"theta": "rad", "x": "m", "force": "N", "eta": "LQR cost",
                         "backlog_bits": "bits", "power_dbm": "dBm", "sinr_db": "dB",
                         "subband_mask": "bit k: sub-band k", "aoi_controller_ms": "ms",
                         "aoi_actuator_ms": "ms", "downlink_sinr_db": "dB"}

class RecordingError(UsageError):
    """A recording cannot be written or read (missing, corrupt, not a Rerun file)."""


@dataclass
class RecordingInfo:
    """What [`record`][cosim.recording.record] wrote, and how long it took."""

    path: Path
    recorded: list[tuple[str, int]]
    rows: int
    seconds: float
    power_range_dbm: tuple[float, float]


def power_dbm(power_mw: np.ndarray) -> np.ndarray:
    """mW -> dBm, NaN where the power is 0 (silent)."""
    return np.where(power_mw > 0, mw_to_dbm(np.where(power_mw > 0, power_mw, 1.0)), np.nan)


def _held(dbm: np.ndarray) -> np.ndarray:
    """Each column's latest non-NaN value along axis 0 (NaN before the first one)."""
    steps = np.arange(dbm.shape[0])[:, None]
    idx = np.maximum.accumulate(np.where(np.isnan(dbm), -1, steps), axis=0)
    held = np.take_along_axis(dbm, np.maximum(idx, 0), axis=0)
    return np.where(idx >= 0, held, np.nan)


def _subnet_colours(n: int) -> np.ndarray:
    """``n`` distinguishable line colours (golden-ratio hues)."""
    h = (np.arange(n) * 0.618033988749895) % 1.0
    k = (np.array([5.0, 3.0, 1.0])[None, :] + h[:, None] * 6.0) % 6.0
    rgb = 0.85 - 0.6 * np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)
    return np.round(rgb * 255).astype(np.uint8)


def _circle(centre: np.ndarray, radius: float, points: int = 48) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * np.pi, points + 1)
    return centre + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def _mean_lqr_table(scheme: str, episode: int, mean_lqr: np.ndarray, theta: np.ndarray,
                    dbm: np.ndarray, state: str = "theta",
                    classes: Sequence[str] | None = None) -> str:
    """The episode's per-plant table (markdown); with subnetwork classes (``classes[n]``: the
    class name of plant n) a class column and, below, each class's mean and max cost."""
    tx = ~np.isnan(dbm)
    unit = " (rad)" if state == "theta" else ""
    cls_head, cls_rule = ("class | ", "---|") if classes is not None else ("", "")
    lines = [f"### {scheme}, episode {episode}: per-plant mean LQR cost", "",
             f"| subnet | {cls_head}mean LQR cost | max abs({state}){unit} | TTIs transmitting "
             "| mean power (dBm) |", f"|---:|{cls_rule}---:|---:|---:|---:|"]
    for n, cost in enumerate(mean_lqr):
        p = f"{np.nanmean(dbm[:, n]):.1f}" if tx[:, n].any() else "-"
        c = f"{classes[n]} | " if classes is not None else ""
        lines.append(f"| {n:02d} | {c}{cost:.4g} | {np.max(np.abs(theta[:, n])):.3g} | "
                     f"{int(tx[:, n].sum())} | {p} |")
    if classes is not None:
        lines += ["", "| class | plants | mean of the mean LQR cost | max |",
                  "|---|---:|---:|---:|"]
        for name in dict.fromkeys(classes):
            mine = np.array([c == name for c in classes])
            lines.append(f"| {name} | {int(mine.sum())} | {mean_lqr[mine].mean():.4g} | "
                         f"{mean_lqr[mine].max():.4g} |")
    return "\n".join(lines)


def _log_episode(rec: rr.RecordingStream, scenario: Scenario, res: SimulationResult, i: int,
                 lo: float, hi: float) -> int:
    """Log episode ``i`` of ``res`` (its trace); return the number of rows sent. A hall of
    more than [`HALL_SUBNETWORKS`][cosim.hall_recording.HALL_SUBNETWORKS] subnetworks is
    logged as one map ([`cosim.hall_recording`][cosim.hall_recording])."""
    import rerun as rr

    from cosim.hall_recording import HALL_SUBNETWORKS, log_hall_episode

    tr = res.trace
    assert tr is not None
    if tr.eta.shape[2] > HALL_SUBNETWORKS:
        return log_hall_episode(rec, scenario, res, i)
    scheme, ep = res.scheme, int(res.episodes[i])
    steps, n_sub = tr.eta.shape[1], tr.eta.shape[2]
    series = dense_series(tr)
    styled = (styled_state(tr), "power_dbm")
    ms = np.arange(steps)
    every = _time(ms)
    dbm = power_dbm(tr.power_mw[i])
    tx = ~np.isnan(dbm)
    colours = _subnet_colours(n_sub)
    rows = 0
    for n in range(n_sub):
        base = entity_path(scheme, ep, "subnet", n)
        for leaf, values in series.items():
            rec.send_columns(f"{base}/{leaf}", indexes=[every],
                             columns=rr.Scalars.columns(scalars=values[i, :, n]),
                             strict=True)
            rows += steps
        when = ms[tx[:, n]]
        if when.size:
            t_tx = _time(when)
            rec.send_columns(f"{base}/power_dbm", indexes=[t_tx],
                             columns=rr.Scalars.columns(scalars=dbm[tx[:, n], n]), strict=True)
            rec.send_columns(f"{base}/sinr_db", indexes=[t_tx],
                             columns=rr.Scalars.columns(scalars=tr.sinr_db[i, tx[:, n], n]),
                             strict=True)
            rows += 2 * when.size
        for leaf, field in AOI.items():
            rec.send_columns(f"{base}/{leaf}", indexes=[every], strict=True,
                             columns=rr.Scalars.columns(
                                 scalars=getattr(tr, field)[i, :, n].astype(float)))
            rows += steps
        sent = ~np.isnan(tr.downlink_sinr_db[i, :, n])
        if sent.any():  # the downlink over the air: the TTIs with a command
            rec.send_columns(f"{base}/downlink_sinr_db", indexes=[_time(ms[sent])],
                             columns=rr.Scalars.columns(scalars=tr.downlink_sinr_db[i, sent, n]),
                             strict=True)
            rows += int(sent.sum())
        if scenario.radio.subbands > 1:  # the sub-band mask of every step (0: silent)
            rec.send_columns(f"{base}/subband_mask", indexes=[every], strict=True,
                             columns=rr.Scalars.columns(scalars=tr.subbands[i, :, n]))
            rows += steps
        for leaf in styled:  # one colour per subnetwork in the blueprint's two plots
            rec.log(f"{base}/{leaf}", rr.SeriesLines(colors=colours[n], names=f"{n:02d}"),
                    static=True)
    # the layout: static geometry, colours over time
    lay = entity_path(scheme, ep, "layout")
    ap, sensor = res.ap[i], res.sensor[i]
    w, h = scenario.deployment.area_m
    r = scenario.deployment.radius_m
    # with subnetwork classes each access point is labelled with its class's name too
    names = None if res.classes is None else [res.class_names[c] for c in res.classes[i]]
    labels = [f"{n:02d}" + (f" {names[n]}" if names else "") for n in range(n_sub)]
    rec.log(f"{lay}/area", rr.LineStrips2D([[[0.0, 0.0], [w, 0.0], [w, h], [0.0, h], [0.0, 0.0]]],
                                           colors=[200, 200, 200]), static=True)
    # positions: static, or (moving subnetworks) over time in _log_motion
    moving = res.ap_track is not None
    rec.log(f"{lay}/access_points", rr.Points2D.from_fields(
        positions=None if moving else ap, radii=0.15, labels=labels,
        colors=[230, 230, 230]), static=True)
    rec.log(f"{lay}/links", rr.LineStrips2D.from_fields(
        strips=None if moving else np.stack([ap, sensor], axis=1), radii=0.02,
        colors=None if moving else [150, 150, 150]), static=True)
    rec.log(f"{lay}/subnets", rr.LineStrips2D.from_fields(
        strips=None if moving else [_circle(c, r) for c in ap], radii=0.05), static=True)
    rec.log(f"{lay}/sensors", rr.Points2D.from_fields(positions=None if moving else sensor,
                                                      radii=0.2), static=True)
    sizes = np.full(steps, n_sub)
    rec.send_columns(f"{lay}/subnets", indexes=[every], strict=True, columns=rr.LineStrips2D
                     .columns(colors=power_colours(_held(dbm), lo, hi).reshape(-1, 4))
                     .partition(sizes))
    rec.send_columns(f"{lay}/sensors", indexes=[every], strict=True, columns=rr.Points2D
                     .columns(colors=power_colours(dbm, lo, hi).reshape(-1, 4))
                     .partition(sizes))
    rows += 2 * steps
    if scenario.radio.subbands > 1:  # the floor's links coloured by their sub-band
        rec.send_columns(f"{lay}/links", indexes=[every], strict=True, columns=rr.LineStrips2D
                         .columns(colors=subband_colours(held_mask(tr.subbands[i]))
                                  .reshape(-1, 4)).partition(sizes))
        rows += steps
    if moving:  # moving subnetworks: positions at every update
        rows += _log_motion(rec, scenario, res, i, lay, tr.sinr_db[i])
    rec.log(entity_path(scheme, ep, "mean_lqr"),
            rr.TextDocument(_mean_lqr_table(scheme, ep, res.mean_lqr[i], series[styled[0]][i],
                                            dbm, styled[0], names),
                            media_type=rr.MediaType.MARKDOWN), static=True)
    return rows


SINR_RANGE_DB = (-10.0, 40.0)
"""Colour range of the moving links' SINR (a display choice, not a model number)."""


def _log_motion(rec: rr.RecordingStream, scenario: Scenario, res: SimulationResult, i: int,
                lay: str, sinr_db: np.ndarray) -> int:
    """The moving floor of episode ``i``: access points, sensors, their links and circles at
    the time of every position update (every ``mobility.update_ms``), and each link coloured
    by its subnetwork's latest SINR (viridis over [`SINR_RANGE_DB`][cosim.recording.SINR_RANGE_DB],
    grey before its first transmission)."""
    import rerun as rr

    assert res.ap_track is not None  # logged for moving subnetworks only
    track = res.ap_track[i]  # [U + 1, N, 2]
    offset = res.sensor[i] - res.ap[i]
    upd, n_sub = track.shape[0], track.shape[1]
    period = scenario.deployment.mobility.update_ms
    at = _time(np.arange(upd) * period)
    sensors = track + offset
    sizes = np.full(upd, n_sub)
    rec.send_columns(f"{lay}/access_points", indexes=[at], strict=True,
                     columns=rr.Points2D.columns(positions=track.reshape(-1, 2))
                     .partition(sizes))
    rec.send_columns(f"{lay}/sensors", indexes=[at], strict=True,
                     columns=rr.Points2D.columns(positions=sensors.reshape(-1, 2))
                     .partition(sizes))
    links = np.stack([track, sensors], axis=2).reshape(-1, 2, 2)
    r = scenario.deployment.radius_m
    rings = np.array([_circle(c, r) for c in track.reshape(-1, 2)])
    rec.send_columns(f"{lay}/links", indexes=[at], strict=True,
                     columns=rr.LineStrips2D.columns(strips=list(links)).partition(sizes))
    rec.send_columns(f"{lay}/subnets", indexes=[at], strict=True,
                     columns=rr.LineStrips2D.columns(strips=list(rings)).partition(sizes))
    if scenario.radio.subbands == 1:  # (with sub-bands the links show their sub-band)
        held = _held(sinr_db)
        colours = power_colours(held, *SINR_RANGE_DB)
        every = _time(np.arange(sinr_db.shape[0]))
        rec.send_columns(f"{lay}/links", indexes=[every], strict=True,
                         columns=rr.LineStrips2D.columns(colors=colours.reshape(-1, 4))
                         .partition(np.full(sinr_db.shape[0], n_sub)))
    return 4 * upd + sinr_db.shape[0]


def _about(scenario: Scenario, recorded: Sequence[tuple[str, int]], lo: float,
           hi: float) -> str:
    return "\n".join([
        f"## cosim recording: {scenario.name}",
        "",
        f"N = {scenario.deployment.subnetworks} subnetworks, {scenario.horizon_steps} steps "
        f"of 1 ms on the `{TIMELINE}` timeline.",
        "",
        "Recorded: " + ", ".join(f"{s} episode {e}" for s, e in recorded) + ".",
        "",
        "Per subnetwork `<scheme>/ep<e>/subnet/<nn>/`: " + ", ".join(
            f"`{k}` ({UNITS[k]})" for k in [*DENSE, *SPARSE]) + "; power and SINR only in "
        "TTIs where the subnetwork transmits.",
        "",
        f"Layout colours: viridis from {lo:.1f} dBm (dark) to {hi:.1f} dBm (yellow); "
        "circles show the power of the subnetwork's latest transmission, sensors the power "
        "in the current TTI (grey: silent).",
    ])


def record(path: str | Path, scenario: Scenario, results: Sequence[SimulationResult],
           blueprint: bool = True) -> RecordingInfo:
    """Write the traces of ``results`` (simulated with ``trace=True``) to the .rrd ``path``.

    The file is written next to ``path`` and renamed into place when complete.
    """
    import rerun as rr

    start = perf_counter()
    path = Path(path)
    traces = []
    for res in results:
        if res.trace is None:
            raise ValueError(f"{res.scheme}: simulate with trace=True to record it")
        traces.append(res.trace)
    recorded = [(res.scheme, int(e)) for res in results for e in res.episodes]
    if not recorded:
        raise ValueError("nothing to record")
    hi = float(scenario.radio.p_max_dbm)
    tx_dbm = [power_dbm(tr.power_mw[tr.power_mw > 0]) for tr in traces]
    lows = [float(np.min(d)) for d in tx_dbm if d.size]
    lo = min(lows) if lows else hi - 1.0
    lo = min(lo, hi - 1.0)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4(), send_properties=False)
    bp = None
    if blueprint:
        from viz.blueprint import default_blueprint

        bp = default_blueprint(recorded, scenario.deployment.subnetworks,
                               scenario.deployment.area_m)
    rows = 0
    # The SDK encodes into an in-memory binary stream (a few MB per recorded episode) that
    # this process writes with ordinary file I/O: a full disk or a read-only place raises
    # OSError here (one line, nothing partial), where the SDK's own file writer
    # (rec.save) logs multi-line errors and hangs in flush(). The stream is read once, at
    # the end: each read is a complete .rrd of its own, so pieces cannot be concatenated.
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:  # a complete .rrd, or none
        stream = rr.binary_stream(rec)  # the same as rec.binary_stream(), typed
        try:
            if bp is not None:
                rec.send_blueprint(bp, make_active=False, make_default=True)
            rec.send_recording_name(f"{scenario.name}: " + ", ".join(r.scheme for r in results))
            rec.log("about", rr.TextDocument(_about(scenario, recorded, lo, hi),
                                             media_type=rr.MediaType.MARKDOWN), static=True)
            for res in results:
                for i in range(len(res.episodes)):
                    rows += _log_episode(rec, scenario, res, i, lo, hi)
            rec.flush()
        finally:
            rec.disconnect()  # the stream is complete before the file is renamed (or removed)
        fh.write(stream.read(flush=True) or b"")
        fh.flush()
        os.fsync(fh.fileno())
    return RecordingInfo(path, recorded, rows, perf_counter() - start, (lo, hi))


def record_schemes(path: str | Path, scenario: Scenario, schemes: Sequence[str], episodes: int,
                   seed: int, batch_size: int, show: bool = True) -> RecordingInfo:
    """Re-simulate episodes 0..episodes-1 of each scheme with traces and record them.

    A separate traced run keeps the main run trace-free (its memory does not grow with the
    horizon); episodes depend on (scenario, seed, index) only, so they are the same episodes
    as the run's. A large hall (the map of [`cosim.hall_recording`][cosim.hall_recording]) keeps a
    thin trace: its costs and powers only."""
    from cosim.engine import simulate
    from cosim.hall_recording import HALL_SUBNETWORKS

    trace: bool | str = "thin" if scenario.deployment.subnetworks > HALL_SUBNETWORKS else True
    traced = []
    with progress(len(schemes), f"{'recording':>16}", "scheme", show=show) as bar:
        for name in schemes:
            traced.append(simulate(scenario, name, episodes=episodes, seed=seed, trace=trace,
                                   batch_size=batch_size))
            bar.update(1)
    return record(path, scenario, traced)


# ---- reading back ------------------------------------------------------------------------
def _reader(path: str | Path) -> Any:
    import rerun as rr

    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such recording file")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            reader = rr.chunk.RrdReader(path)
            stores = reader.recordings()
        if any("no footer" in str(w.message) for w in caught):
            raise RecordingError(f"{path}: incomplete Rerun recording (no footer; was writing "
                                 "it interrupted?)")
        if not stores:
            raise RecordingError(f"{path}: holds no Rerun recording")
    except RecordingError:
        raise
    except Exception as exc:  # the SDK's own message says what is wrong with the file
        raise RecordingError(f"{path}: not a readable Rerun .rrd file "
                             f"({str(exc).splitlines()[0]})") from None
    return reader


def check_rrd(path: str | Path) -> list[str]:
    """The recording ids in the .rrd ``path``; [`RecordingError`][cosim.recording.RecordingError] if
    it is not one."""
    return [s.recording_id for s in _reader(path).recordings()]


def read_series(path: str | Path, prefix: str = "/") -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every scalar series under entity ``prefix`` in the recording: path -> (ms, values).

    Reads with the SDK's chunk API (``rerun.chunk.RrdReader``), no viewer needed.
    """
    import pyarrow as pa

    reader = _reader(path)
    prefix = "/" + prefix.strip("/")
    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    try:
        for chunk in reader.stream().filter(content=f"{prefix.rstrip('/')}/**",
                                            has_timeline=TIMELINE):
            batch = chunk.to_record_batch()
            names = batch.schema.names
            if "Scalars:scalars" not in names:
                continue
            t = batch.column(names.index(TIMELINE)).cast(pa.int64()).to_numpy()
            vals = batch.column(names.index("Scalars:scalars")).flatten().to_numpy()
            parts.setdefault(chunk.entity_path, []).append((t // 1_000_000, vals))
    except Exception as exc:
        raise RecordingError(f"{path}: cannot be read ({str(exc).splitlines()[0]})") from None
    out = {}
    for ent, chunks in parts.items():
        t = np.concatenate([c[0] for c in chunks])
        v = np.concatenate([c[1] for c in chunks])
        order = np.argsort(t, kind="stable")
        out[ent] = (t[order], v[order])
    return out


def read_component(path: str | Path, entity: str, column: str
                   ) -> tuple[np.ndarray, list[np.ndarray]]:
    """The values of one component of ``entity`` over time, e.g. ``Points2D:positions``:
    (ms, [one array of that row's values per time]), in time order (chunk API, no viewer)."""
    import pyarrow as pa

    reader = _reader(path)
    rows: list[tuple[int, np.ndarray]] = []
    try:
        for chunk in reader.stream().filter(content=entity, has_timeline=TIMELINE):
            batch = chunk.to_record_batch()
            names = batch.schema.names
            if column not in names:
                continue
            t = batch.column(names.index(TIMELINE)).cast(pa.int64()).to_numpy() // 1_000_000
            for ms, cell in zip(t, batch.column(names.index(column)).to_pylist(), strict=True):
                rows.append((int(ms), np.asarray(cell, dtype=float)))
    except Exception as exc:
        raise RecordingError(f"{path}: cannot be read ({str(exc).splitlines()[0]})") from None
    rows.sort(key=lambda r: r[0])
    return np.array([r[0] for r in rows]), [r[1] for r in rows]


# ---- cost ---------------------------------------------------------------------------------
def measure_overhead(scenario: Scenario, scheme: str, directory: str | Path,
                     seed: int | None = None) -> dict[str, float]:
    """What recording one episode costs, against that episode's simulation time.

    Simulates episode 0 of ``scheme`` without and with a trace, then records it twice into
    ``directory``: the first recording of a process also pays one-time imports (rerun,
    its blueprint module, pyarrow's pandas shim); the second is the steady cost. Returns
    seconds (``simulate_s``, ``simulate_trace_s``, ``record_first_s``, ``record_s``) and
    ``overhead`` = record_s / simulate_s, ``trace_overhead`` = simulate_trace_s / simulate_s - 1.
    """
    from cosim.engine import simulate

    directory = Path(directory)
    plain = simulate(scenario, scheme, episodes=1, seed=seed)
    traced = simulate(scenario, scheme, episodes=1, seed=seed, trace=True)
    first = record(directory / f"{scheme}-first.rrd", scenario, [traced]).seconds
    steady = record(directory / f"{scheme}.rrd", scenario, [traced]).seconds
    return {"simulate_s": plain.elapsed_s, "simulate_trace_s": traced.elapsed_s,
            "record_first_s": first, "record_s": steady,
            "overhead": steady / plain.elapsed_s,
            "trace_overhead": traced.elapsed_s / plain.elapsed_s - 1.0}


def format_overhead(scheme: str, m: dict[str, float]) -> str:
    """One line for ``cosim bench --record-overhead``."""
    return (f"{'':>16} recording 1 episode: {m['record_s']:.3f} s (first in process "
            f"{m['record_first_s']:.3f} s) = {100 * m['overhead']:.1f}% of its simulation "
            f"({m['simulate_s']:.3f} s; a traced run {m['simulate_trace_s']:.3f} s)")
