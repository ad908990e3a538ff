"""The compiled work of each engine event, over the whole [episode, subnetwork] batch,
one module per stage: ``plant`` (advance, cost), ``buffers`` (enqueue, the drain),
``medium`` (subslot: the SINR), ``subband_medium`` (subslot_subbands: K co-channel sets),
``controller`` (actuate, decide), ``fading`` (ar1_gain), ``histogram`` (bins without log10)
and ``layout`` (the packed state).

Every function here is one event's work (numba ``@njit(cache=True)``, no fastmath: IEEE
arithmetic in a fixed order, so an episode's numbers do not depend on its batch):

* [`advance`][cosim.kernels.plant.advance]   plant:      x(t) = A x(t-1) + B u(t-1) + w(t-1),
  clipped (and wrapped)
* [`cost`][cosim.kernels.plant.cost]      plant:      eta = x'Qx + u'Ru and the controller's view of
  it, with the
                    metrics of the sample (mean-cost sum, threshold exceedances, |x| and
                    |theta| histograms)
* [`enqueue`][cosim.kernels.buffers.enqueue]   sensors:    the due plants' noisy states into their
  FIFO buffers
* [`subslot`][cosim.kernels.medium.subslot]   radio:      SINR of the transmitting links (eq. (5)),
  Shannon rate,
                    buffer drain, the newest delivered packet into the controller's inbox,
                    the SINR metric; with ``owner >= 0`` (round robin) only that column works
* [`actuate`][cosim.kernels.controller.actuate]   controller: u = -K x~ from the queued decision
  (delay d >= 1)
* [`decide`][cosim.kernels.controller.decide]    controller: the TTI's inbox into the delay queue (d
  >= 1) or straight
                    into the force (d = 0); the inbox is emptied
* [`downlink`][cosim.kernels.downlink.downlink]  downlink:   (over the air) the commands' SINR at
  the actuators and their reception; a lost one leaves the force held
  ([`downlink_sparse`][cosim.kernels.downlink.downlink_sparse] on the sparse medium)
* [`ages`][cosim.kernels.ages.ages]      controller: the age of information at the controller and
  at the actuator, per plant and TTI
* [`class_sinr`][cosim.kernels.classes.class_sinr]  medium: (subnetwork classes) each class's
  transmissions and their SINRs in dB, after every sub-slot

* [`ar1_gain`][cosim.kernels.fading.ar1_gain]  channel:    the AR(1) fading step and the gains of a
  TTI (fading.py),
                    with given draws; [`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter],
                    [`ar1_gain_box_muller`][cosim.kernels.fading.ar1_gain_box_muller] and
                    [`block_gain_counter`][cosim.kernels.fading.block_gain_counter] make their
                    draws from the counter-based generators (counter_rng.py)

Interference is summed transmitter by transmitter in index order; a buffer that does not
transmit is not touched; the histogram bin of |v| is a table lookup plus edge comparisons
instead of a log10 ([`histogram_edges`][cosim.kernels.histogram.histogram_edges]: the same bins as
the log10 formula). The numbers of whole runs are pinned by tests/test_golden.py (bit for bit on one
machine; within 1e-9 of each field's magnitude across BLAS kernels and builds:
docs/reproducibility.md).

State lives in a few packed arrays (fewer arguments: a numba call costs ~0.1 us per array
argument), indexed by the row constants below; [`cosim.engine.BatchState`][cosim.engine.BatchState]
owns them and gives the rest of the code named views (``plant_f``, ``plant_i``: per-plant float and
int rows; ``meter_f``, ``meter_i``: per-episode meters). The radio kernels take them in
groups, plain tuples that numba types as fast as separate arrays: ``buffers``, ``link`` and
``meters`` (cosim/kernels/buffers.py). Helpers that take arrays are inlined
(``inline="always"``) and called once per slot, not per link or plant: every call with array
arguments, and every unpacking of a group, pays reference counting.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def drop_stale_caches(package: Path, caches: list[Path]) -> list[Path]:
    """numba keys a function's on-disk cache on its own file's stamp only, but the kernels
    inline helpers of sibling modules (``counter_rng``'s draws, ``link``'s error model): an
    edit of a helper would leave its callers' cached machine code stale, silently. So the
    caches of the package are dropped whenever any of its sources changes: the digest of its
    ``*.py`` files is kept beside the caches (``cosim-kernels.sha256``). Returns the cache
    folders that were emptied."""
    sources = sorted(package.glob("*.py"))
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    emptied = []
    for cache in caches:
        stamp = cache / "cosim-kernels.sha256"
        try:
            if stamp.is_file() and stamp.read_text() == digest:
                continue
            if cache.is_dir():
                for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
                    f.unlink(missing_ok=True)
                emptied.append(cache)
            else:  # nothing cached yet: stamp the folder the caches will be written to
                cache.mkdir(parents=True, exist_ok=True)
            tmp = cache / f".cosim-kernels.{os.getpid()}.tmp"
            tmp.write_text(digest)
            tmp.replace(stamp)
        except OSError:  # a read-only install: numba then caches elsewhere or not at all
            continue
    return emptied


def _numba_caches(package: Path) -> list[Path]:
    """Where numba caches this package's kernels: ``__pycache__`` beside them, or the mirror
    of their folder under ``NUMBA_CACHE_DIR``."""
    out = [package / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        out.append(Path(os.environ["NUMBA_CACHE_DIR"]) / str(package).lstrip(os.sep))
    return out


def cache_is_cold(caches: list[Path]) -> bool:
    """Whether none of ``caches`` holds a compiled kernel yet (the first run after an install
    or an edit compiles every kernel: about 10 s)."""
    return not any(cache.is_dir() and any(cache.glob("*.nbi")) for cache in caches)


_HERE = Path(__file__).resolve().parent
drop_stale_caches(_HERE, _numba_caches(_HERE))
COLD = cache_is_cold(_numba_caches(_HERE))
"""No kernel was cached when this process started: its first simulation compiles them."""

from cosim.kernels.ages import ages
from cosim.kernels.buffers import enqueue
from cosim.kernels.classes import (
    actuate_each,
    advance_each,
    class_sinr,
    cost_each,
    decide_each,
    enqueue_each,
)
from cosim.kernels.controller import actuate, decide
from cosim.kernels.downlink import downlink, downlink_sparse
from cosim.kernels.fading import (
    ar1_gain,
    ar1_gain_box_muller,
    ar1_gain_counter,
    block_gain_counter,
)
from cosim.kernels.histogram import hist_bins, histogram_edges, histogram_table
from cosim.kernels.layout import *  # noqa: F403 - the row constants, by name
from cosim.kernels.layout import pack_model
from cosim.kernels.medium import subslot
from cosim.kernels.plant import advance, cost, settle
from cosim.kernels.subband_medium import subslot_subbands

__all__ = ["actuate", "actuate_each", "advance", "advance_each", "ages", "ar1_gain",
           "ar1_gain_box_muller", "ar1_gain_counter", "block_gain_counter", "class_sinr", "cost",
           "cost_each", "decide", "decide_each", "downlink", "downlink_sparse", "enqueue",
           "enqueue_each", "hist_bins", "histogram_edges", "histogram_table", "pack_model",
           "settle", "subslot", "subslot_subbands"]
