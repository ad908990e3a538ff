"""One fully loaded TTI per deployment: the Shannon rates each scheme gives when every sensor
has data (``cosim rates``).

A snapshot, no plant and no time: the scheme picks the powers with every buffer non-empty
and every plant at cost ``eta``, the shared medium ([`RadioMedium`][cosim.medium.RadioMedium])
resolves the SINRs (paper eq. (5)) and the rates B log2(1 + SINR) of all links are returned.
It shows how far MPR's rates are from fixed power's.
"""

from __future__ import annotations

import numpy as np

from cosim.episodes import draw_setup
from cosim.medium import RadioMedium
from cosim.radio import dbm_to_mw, noise_power_mw
from cosim.scenario import Scenario
from cosim.schemes import SlotView, make_scheme
from cosim.sparse_medium import SparseMedium


def full_load_rates(scenario: Scenario, scheme: str, episodes: int, seed: int,
                    eta: float = 0.0, batch: int = 100) -> np.ndarray:
    """Rates (bit/s) of every link, shape [episode, subnetwork], all sensors transmitting:
    the powers ``scheme`` picks when every buffer holds data and every plant's cost is
    ``eta``, through the shared medium's SINR (deployments in batches of ``batch``)."""

    spec = scenario.scheme(scheme)
    sch = make_scheme(spec.name, spec.kind, spec.params)
    radio = scenario.radio
    noise = noise_power_mw(radio.bandwidth_hz, radio.noise_figure_db, radio.temperature_k)
    p_max = float(dbm_to_mw(radio.p_max_dbm))
    out = []
    for start in range(0, episodes, batch):
        setup = draw_setup(scenario, seed, range(start, min(start + batch, episodes)))
        medium = (RadioMedium(setup.gain, noise, radio.bandwidth_hz)
                  if setup.index is None or setup.dropped is None else  # the sparse medium
                  SparseMedium(setup.gain, setup.index, setup.dropped, noise, radio.bandwidth_hz))
        sch.start_batch(medium)
        busy = np.ones(setup.phase.shape, dtype=bool)
        cost = np.full(busy.shape, eta)
        alloc = sch.allocate(SlotView(0, 0, busy, cost, cost, medium, p_max))
        active = alloc.active & busy
        out.append(np.where(active, medium.rate(medium.sinr(alloc.power_mw, active,
                                                            alloc.isolated)), 0.0))
    return np.concatenate(out)
