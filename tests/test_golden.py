"""The engine reproduces its golden outputs (tests/golden): every accumulator of sixteen
small runs (five schemes x delay 0 and 1; four schemes with AR(1) fading, process noise,
delay 2, a 2-packet buffer and the controller's cost; two traced runs under block fading)."""

import numpy as np
import pytest

from tests.golden import ACCUMULATORS, GOLDEN, cases, record, run_case

_GOLD = np.load(GOLDEN)


@pytest.mark.parametrize("name", list(cases()))
def test_engine_reproduces_its_golden_outputs(name):
    got = record(run_case(name), name)
    want = {k: _GOLD[k] for k in _GOLD.files if k.startswith(f"{name}/")}
    assert set(got) == set(want)
    for key, value in want.items():
        if value.dtype.kind in "iu":
            np.testing.assert_array_equal(got[key], value, err_msg=key)
        else:
            np.testing.assert_allclose(got[key], value, rtol=1e-12, atol=0, err_msg=key)
    assert {f"{name}/{f}" for f in ACCUMULATORS} <= set(want)
