"""The finite-blocklength link (``radio.link_model: finite_blocklength``, cosim/kernels/link.py,
docs/short-packets.md): the error probability against values worked out by hand, the drain's
rule on a single transmitter slot by slot (carried totals of a packet that spans slots, the
spare channel uses, a lost packet at the head), FBL never delivering more than Shannon,
batch independence of the draws, unchanged identities, and bad input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from faults import cli, one_line
from scipy.stats import norm

from cosim import kernels
from cosim.engine import simulate
from cosim.kernels import layout
from cosim.kernels.counter_rng import uniforms
from cosim.kernels.link import error_probability
from cosim.radio import fbl_error_probability
from cosim.rng import Stream, counter_keys
from cosim.scenario import load_scenario

N30 = Path(__file__).resolve().parents[1] / "scenarios" / "n30.yaml"
FBL = "radio.link_model=finite_blocklength"
LOG2E_SQ = 1.0 / math.log(2.0) ** 2  # log2(e)^2 = 2.0813689810056077

# (SINR, n, b, epsilon): C = log2(1 + SINR) = 1, 2, 3 bit per use, V = (1 - (1 + SINR)^-2)
# log2(e)^2 = 0.75, 0.9375, 0.984375 x 2.08137, and x = (n C - b + log2(n) / 2) / sqrt(n V):
#   SINR 1, n 1000, b 950: x = (1000 - 950 + 4.98289) / sqrt(1561.027) = 1.391626, Q = 0.0820179
#   SINR 3, n 500,  b 980: x = (1000 - 980 + 4.48289) / sqrt(975.642)  = 0.783822, Q = 0.2165722
#   SINR 7, n 300,  b 880: x = (900 - 880 + 4.11446)  / sqrt(614.654)  = 0.972660, Q = 0.1653611
HAND = [(1.0, 1000, 950, 0.0820179011042877), (3.0, 500, 980, 0.2165722332459658),
        (7.0, 300, 880, 0.16536108977597375)]


@pytest.mark.parametrize(("sinr", "n", "b", "eps"), HAND)
def test_error_probability_equals_the_hand_table(sinr, n, b, eps):
    assert fbl_error_probability(sinr, n, b) == pytest.approx(eps, rel=1e-12)
    c, v = math.log2(1 + sinr), (1 - (1 + sinr) ** -2) * LOG2E_SQ
    assert norm.sf((n * c - b + math.log2(n) / 2) / math.sqrt(n * v)) == pytest.approx(eps,
                                                                                        rel=1e-12)
    # the kernel's form from the totals n, n C, n V
    assert error_probability(float(n), n * c, n * v, float(b)) == pytest.approx(eps, rel=1e-12)


def test_error_probability_limits():
    """More channel uses or SINR lower epsilon; SINR 0 cannot code; at the Shannon limit
    n C = b only the log2(n) / 2 term is left, epsilon just below 1/2."""
    e = fbl_error_probability(np.array([0.5, 1.0, 2.0]), 3000, 2000)
    assert e[0] > e[1] > e[2]
    assert fbl_error_probability(1.0, 2000, 1024) < fbl_error_probability(1.0, 1100, 1024)
    assert fbl_error_probability(0.0, 1000, 10) == 1.0
    n = 3000.0
    x = 0.5 * math.log2(n) / math.sqrt(n * 0.75 * LOG2E_SQ)  # SINR 1, b = n
    assert fbl_error_probability(1.0, n, n) == pytest.approx(norm.sf(x), rel=1e-12)
    assert 0.4 < fbl_error_probability(1.0, n, n) < 0.5


# ---- the rule, one transmitter slot by slot --------------------------------------------
PBITS, BW, DUR = 1024.0, 3e6, 1e-3  # n = 3000 channel uses per slot
INFO = 0.6 * PBITS  # the slot's n C: 614.4 bits, a packet needs 1 2/3 slots
SINR = 2.0 ** (INFO / (BW * DUR)) - 1.0


def _state(count: int):
    st = layout
    plant_f = np.zeros((st.plant_rows(4, 1)[3], 1, 1))
    plant_i = np.zeros((st.PLANT_I_ROWS, 1, 1), dtype=np.int64)
    plant_f[st.HEAD_BITS] = PBITS
    plant_i[st.COUNT] = count
    ring_x = np.arange(16.0).reshape(1, 1, 4, 4)
    ring_t = np.array([[[10, 12, 14, 16]]])
    return plant_f, plant_i, np.ones((1, 1), dtype=bool), ring_x, ring_t


def _slot(state, keys, tick):
    """One slot of the single-band kernel, noise 1, gain 1, power = SINR."""
    meters = np.zeros((1, 2)), np.zeros((1, 4), dtype=np.int64)
    link = (np.array([1.0, BW, DUR, PBITS]), True, keys, np.full((1, 1), float(PBITS)))
    kernels.subslot(state, link, meters, np.ones((1, 1, 1)),
                    (np.full((1, 1), SINR), np.ones((1, 1), dtype=bool), True, -1), tick)


def _u(keys, tick, k):
    return float(uniforms(keys[0], np.array([tick * 1 * 4 + k]))[0])  # ((tick N + n) L + k)


def test_a_packet_over_two_slots_is_one_codeword():
    """Slot 1 sends 614.4 of the head's 1024 bits (carried: n = 3000, n C, n V); slot 2 ends
    it with 2/3 of its channel uses (409.6 of 614.4 bits): epsilon from n = 5000, n C = 1024
    bits, n V = 5000 V, the outcome u >= epsilon with u of counter ((tick N + n) L + 0); a
    delivered head leaves the 2nd packet partly sent with the last third of the slot, a lost
    one stays at the head with all its bits, nothing behind it moves."""
    keys = counter_keys(7, [0], Stream.LINK_ERROR)
    v = (1 - (1 + SINR) ** -2) * LOG2E_SQ
    eps = float(norm.sf((0.5 * math.log2(5000.0)) / math.sqrt(5000.0 * v)))
    assert 0.4 < eps < 0.5  # at the Shannon limit: about a coin flip
    seen = set()
    for tick in range(1, 40):
        state = _state(2)
        plant_f, plant_i = state[0], state[1]
        _slot(state, keys, tick - 1)
        assert plant_f[layout.HEAD_BITS, 0, 0] == pytest.approx(PBITS - INFO)
        np.testing.assert_allclose(plant_f[[layout.ACC_N, layout.ACC_I, layout.ACC_W], 0, 0],
                                   [3000.0, INFO, 3000.0 * v], rtol=1e-12)
        assert plant_i[layout.DELIVERED, 0, 0] == 0
        _slot(state, keys, tick)
        ok = _u(keys, tick, 0) >= eps
        seen.add(ok)
        if ok:
            assert plant_i[layout.DELIVERED, 0, 0] == 1 and plant_i[layout.COUNT, 0, 0] == 1
            assert plant_i[layout.GOT_TIME, 0, 0] == 10
            assert plant_f[layout.HEAD_BITS, 0, 0] == pytest.approx(PBITS - INFO / 3)
            np.testing.assert_allclose(
                plant_f[[layout.ACC_N, layout.ACC_I, layout.ACC_W], 0, 0],
                [1000.0, INFO / 3, 1000.0 * v], rtol=1e-9)
        else:
            assert plant_i[layout.DELIVERED, 0, 0] == 0 and plant_i[layout.COUNT, 0, 0] == 2
            assert plant_f[layout.HEAD_BITS, 0, 0] == PBITS
            assert plant_i[layout.GOT, 0, 0] == 0
    assert seen == {True, False}  # both outcomes occurred and were checked


def test_spare_channel_uses_lower_the_code_rate():
    """A last packet with room to spare gets the whole slot: 1 packet of 409.6 bits left
    in a slot of 614.4 -> epsilon from n = 6000, n C = 1228.8, n V = 6000 V (tiny), so it
    is delivered at every tick tried."""
    keys = counter_keys(7, [0], Stream.LINK_ERROR)
    v = (1 - (1 + SINR) ** -2) * LOG2E_SQ
    eps = float(norm.sf((2 * INFO - PBITS + 0.5 * math.log2(6000.0)) / math.sqrt(6000.0 * v)))
    assert eps < 1e-3
    for tick in range(1, 30, 2):
        state = _state(1)
        _slot(state, keys, tick - 1)
        _slot(state, keys, tick)
        assert state[1][layout.DELIVERED, 0, 0] == (1 if _u(keys, tick, 0) >= eps else 0)
        assert state[1][layout.DELIVERED, 0, 0] == 1
        assert state[1][layout.COUNT, 0, 0] == 0 and not state[2][0, 0]


# ---- whole runs -------------------------------------------------------------------------
SMALL = ["horizon_steps=600", "deployment.subnetworks=12", "deployment.area_m=[12,12]"]


@pytest.mark.parametrize(("scheme", "extra"), [
    ("no_interference", [*SMALL, "radio.p_max_dbm=-50"]),  # weak links, no interference
    ("rr5", [*SMALL, "radio.p_max_dbm=-40"]),
    ("fixed", ["horizon_steps=600"]),  # N = 30 in 20 m x 20 m: interference decides
])
def test_fbl_never_delivers_more_than_shannon(scheme, extra):
    """Same scenario and seed: per plant, FBL delivers at most what Shannon delivers (the
    same schedule, then losses), and it does lose packets."""
    sh = simulate(load_scenario(N30, extra), scheme, episodes=3, seed=5)
    fb = simulate(load_scenario(N30, [*extra, FBL]), scheme, episodes=3, seed=5)
    assert np.all(fb.delivered <= sh.delivered)
    assert fb.delivered.sum() < sh.delivered.sum()
    np.testing.assert_array_equal(fb.generated, sh.generated)


def test_with_cica_fbl_delivers_less_in_total_but_not_per_plant():
    """CICA closes a loop from the channel to the power: a plant that loses packets under
    FBL sees its cost rise and transmits louder, so per plant FBL may deliver more than
    Shannon (here plant 4 of episode 0: 222 against 169); the total is still lower."""
    extra = ["horizon_steps=600"]
    sh = simulate(load_scenario(N30, extra), "cica", episodes=3, seed=5)
    fb = simulate(load_scenario(N30, [*extra, FBL]), "cica", episodes=3, seed=5)
    assert (fb.delivered[0, 4], sh.delivered[0, 4]) == (222, 169)
    assert fb.delivered.sum() < sh.delivered.sum()
    np.testing.assert_array_equal(fb.generated, sh.generated)


@pytest.mark.parametrize(("scheme", "extra"), [
    ("fixed", []), ("cica", []), ("rr5", ["radio.p_max_dbm=-40"]),
    ("fixed", ["radio.subbands=3", "channel.fading_model=ar1", "channel.doppler_hz=60"]),
])
def test_fbl_episodes_do_not_depend_on_the_batch(scheme, extra):
    """Episode results with batch size 1 equal those with batch size 5 (counter-based draws
    of the episode's own LINK_ERROR words)."""
    sc = load_scenario(N30, [*SMALL, *extra, FBL])
    a = simulate(sc, scheme, episodes=5, seed=9, batch_size=5)
    b = simulate(sc, scheme, episodes=5, seed=9, batch_size=1)
    np.testing.assert_array_equal(a.mean_lqr, b.mean_lqr)
    np.testing.assert_array_equal(a.delivered, b.delivered)
    # and the first episodes alone (a batch of 2 starting elsewhere) are the same episodes
    c = simulate(sc, scheme, episodes=2, seed=9, first_episode=3, batch_size=2)
    np.testing.assert_array_equal(c.mean_lqr, a.mean_lqr[3:])


def test_shannon_identity_is_unchanged():
    """link_model: shannon is the model before the key existed: the stored identity does
    not carry it; finite_blocklength does."""
    sh = load_scenario(N30).model_dict()
    assert "link_model" not in sh["radio"]
    assert load_scenario(N30, [FBL]).model_dict()["radio"]["link_model"] == "finite_blocklength"


def test_unknown_link_model_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = cli(capsys, "run", str(N30), "--episodes", "1", "--set",
                       "horizon_steps=10", "--set", "radio.link_model=foo")
    assert code == 2
    one_line(err, "radio.link_model", "foo")
    assert list(tmp_path.iterdir()) == []
