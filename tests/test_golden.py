"""The engine reproduces its golden outputs (tests/golden): every accumulator of sixteen
small runs (five schemes x delay 0 and 1; four schemes with AR(1) fading, process noise,
delay 2, a 2-packet buffer and the controller's cost; two traced runs under block fading).

Across machines and library builds, not bit for bit: the float fields within
:data:`tests.golden.RTOL` of their magnitude (the measured differences and the margin are in
its docstring and docs/reproducibility.md), the integer fields exactly. The tolerance is
checked from both sides: the cases still pass with the engine's inputs nudged by the size of
a kernel difference, and fail when the LQR gain moves by a relative 1e-7."""

import numpy as np
import pytest

from tests.golden import ACCUMULATORS, GOLDEN, RTOL, cases, gap, record, run_case
from tests.perturb import INPUTS, nudged

_GOLD = np.load(GOLDEN)

KERNEL_SIZED = 2e-11
"""A nudge 4x the measured kernel difference of the LQR gain (5e-12) and 2x that of the
fields (1e-11)."""


def _committed(name):
    return {k: _GOLD[k] for k in _GOLD.files if k.startswith(f"{name}/")}


def _assert_matches(got, want):
    assert set(got) == set(want)
    worst, changed, where = gap(got, want)
    assert changed == 0, f"{changed} integer entries differ"
    assert worst <= RTOL, f"{where}: {worst:.3g} of its magnitude (tolerance {RTOL:g})"


@pytest.mark.parametrize("name", list(cases()))
def test_engine_reproduces_its_golden_outputs(name):
    want = _committed(name)
    _assert_matches(record(run_case(name), name), want)
    assert {f"{name}/{f}" for f in ACCUMULATORS} <= set(want)


@pytest.mark.parametrize("what", INPUTS)
@pytest.mark.parametrize("name", ["d0-cica", "d1-mpr", "moving-cica", "block-rr5",
                                  "counter-ar1-fixed", "counter-block-rr5"])
def test_golden_outputs_hold_with_inputs_nudged_by_a_kernel_difference(name, what):
    """The cases most sensitive to each input (the traced block-fading ones amplify a gain
    nudge 4x) still match with that input moved by :data:`KERNEL_SIZED`."""
    with nudged(what, KERNEL_SIZED):
        got = record(run_case(name), name)
    _assert_matches(got, _committed(name))


@pytest.mark.parametrize("name", ["d0-no_interference", "moving-rr10", "block-fixed"])
def test_the_tolerance_rejects_a_gain_moved_by_1e7(name):
    with nudged("lqr_gain", 1e-7):
        got = record(run_case(name), name)
    worst, _, _ = gap(got, _committed(name))
    assert worst > RTOL
