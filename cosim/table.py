"""Plain-text tables like the paper's Table II."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple


class Column(NamedTuple):
    """One column: the summary key it shows, its heading, its format, and whether it belongs
    to the downlink over the air (shown only when every row holds ``downlink_errors``)."""

    key: str
    head: str
    fmt: str
    downlink: bool = False


COLUMNS = [
    Column("scheme", "scheme", "{}"),
    Column("p99_mean_lqr", "p99 LQR", "{:.3g}"),
    Column("median_mean_lqr", "median", "{:.3g}"),
    Column("mean_mean_lqr", "mean", "{:.3g}"),
    Column("fallen_share", "fallen", "{:.2%}"),
    Column("failure_rate", "FR", "{:.2e}"),
    Column("mean_sinr_db", "SINR dB", "{:.1f}"),
    Column("delivered_share", "delivered", "{:.3f}"),
    Column("dropped_share", "dropped", "{:.3f}"),
    Column("uplink_errors", "UL errors", "{}", downlink=True),
    Column("downlink_errors", "DL errors", "{}", downlink=True),
    Column("downlink_error_share", "DL lost", "{:.3f}", downlink=True),
    Column("mean_downlink_sinr_db", "DL SINR dB", "{:.1f}", downlink=True),
    Column("p99_aoi_actuator_ms", "p99 AoI act ms", "{:.3g}", downlink=True),
]
"""Table II's columns, then those the rows of the downlink over the air add."""


def _cell(fmt: str, v: Any) -> str:
    """A formatted value; ``-`` where there is none (no paper row for a scheme)."""
    return "-" if v is None else fmt.format(v)


def format_table(rows: Sequence[dict[str, Any]], title: str = "",
                 paper: dict[str, float] | None = None) -> str:
    """Render summary rows; ``paper`` maps scheme name to the paper's p99, shown beside
    (``-`` for a scheme it does not name); rows of the downlink over the air add its columns
    (the [`COLUMNS`][cosim.table.COLUMNS] marked ``downlink``)."""
    over_the_air = bool(rows) and all("downlink_errors" in r for r in rows)
    cols = [c for c in COLUMNS if over_the_air or not c.downlink]
    if paper:
        cols.insert(2, Column("paper_p99", "paper p99", "{:.3g}"))
    cells = []
    for r in rows:
        r = dict(r)
        if paper:
            r["paper_p99"] = paper.get(r["scheme"])
        cells.append([_cell(c.fmt, r[c.key]) for c in cols])
    heads = [c.head for c in cols]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(heads)]
    line = "  ".join(h.ljust(w) if i == 0 else h.rjust(w) for i, (h, w) in
                     enumerate(zip(heads, widths, strict=True)))
    out = [title] if title else []
    out += [line, "-" * len(line)]
    for c in cells:
        out.append("  ".join(v.ljust(w) if i == 0 else v.rjust(w) for i, (v, w) in
                             enumerate(zip(c, widths, strict=True))))
    return "\n".join(out)


def class_rows(results: Sequence[Any]) -> list[dict[str, Any]]:
    """Table II rows per subnetwork class (``deployment.classes``): for each result and each
    of its classes, the class's metrics
    ([`SimulationResult.class_summaries`][cosim.results.SimulationResult.class_summaries]) with
    ``scheme`` as ``scheme/class``, and the columns no class has left blank; empty without
    classes."""
    rows = []
    for r in results:
        for name, row in r.class_summaries().items():
            row = {k: v for k, v in row.items() if k != "downlink_errors"}  # no DL columns
            rows.append({**{c.key: None for c in COLUMNS if not c.downlink}, **row,
                         "scheme": f"{r.scheme}/{name}"})
    return rows
