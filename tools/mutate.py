"""A targeted mutation check of the model in ``cosim/``: does the suite catch a wrong number?

Each mutant is a one-line text replacement in one source file of ``cosim/`` (the SINR, the
rate, the drain, the FIFO order, the LQR gain, the cost, the CICA curve, the channel draws,
the noises, the thresholds, the percentiles, ...). For each, the tree is copied once to a
temporary directory, the mutant applied there (the working tree is never touched), a chosen
subset of the tests run against the copy (stopping at the first failure), and the mutant
reported **killed** (by the first failing test) or **survived**. The copy is restored
between mutants. A mutant that crashes the test process (an out-of-bounds write in a kernel)
is run again with numba's bounds checks (``NUMBA_BOUNDSCHECK=1``), so that the report names
the test whose run reaches the bad index.

The subset leaves out every engine-against-engine or golden-output comparison
(``EXCLUDED``): a mutant must be caught by an independent check (the reference model of
``tests/reference``, hand computations, statistics), not by an older copy of itself.

Anchors are source lines: if an anchor is not found exactly once, the script stops with an
error naming the mutant, so the list is maintained as the code moves. Not part of CI (a few
minutes). Usage::

    python tools/mutate.py                 # all mutants
    python tools/mutate.py noise_x1.5 rate # some, by name
    python tools/mutate.py --list
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# independent checks, fastest killers first
TESTS = [
    "tests/test_classes.py",
    "tests/test_plant_matrices.py",
    "tests/test_summary_by_hand.py",
    "tests/test_box_muller.py",
    "tests/test_downlink.py",
    "tests/test_downlink_sparse.py",
    "tests/test_reference.py",
    "tests/test_linear_plants.py",
    "tests/test_timeline.py",
    "tests/test_channel.py",
    "tests/test_fading.py",
    "tests/test_radio.py",
    "tests/test_schemes.py",
    "tests/test_mpr.py",
    "tests/test_subbands.py",
    "tests/test_counter_rng.py",
    "tests/test_mobility.py",
    "tests/test_provenance.py",
    "tests/test_plugins.py",
    "tests/test_plugin_media.py",
    "tests/test_sparse.py",
    "tests/test_subband_sparse.py",
    "tests/test_sparse_mobility.py",
    "tests/test_recording.py",
    "tests/test_limits_memory.py",
    "tests/test_moving_sparse_allocators.py",
]
# engine-against-engine (v2 against v1) and golden-output comparisons: never used here
EXCLUDED = re.compile(r"test_engine_v2|test_buffers|golden")  # v1 is gone: golden only


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str  # relative to the repository root, inside cosim/
    old: str  # the exact source text (must occur once)
    new: str
    what: str


MUTANTS = [
    # the sparse medium: its background, the lists' selection, the far field, the cell list
    Mutant("sparse_no_background", "cosim/kernels/sparse_medium.py",
           "heard = mean * dropped[e, n]", "heard = 0.0 * dropped[e, n]",
           "the dropped interferers' background left out (one band)"),
    Mutant("sparse_subband_background_x2", "cosim/kernels/sparse_medium.py",
           "heard = mean[k] * dropped[e, n]", "heard = 2.0 * mean[k] * dropped[e, n]",
           "the background x 2 on sub-bands"),
    Mutant("neighbours_keep_weaker", "cosim/kernels/neighbours.py",
           "elif gm > large[n, 1]:", "elif gm < large[n, 1]:",
           "the lists keep the weaker interferer instead of the stronger"),
    Mutant("far_field_without_own_shadowing", "cosim/neighbours.py",
           "[rx[:, 0], rx[:, 1]] * own", "[rx[:, 0], rx[:, 1]]",
           "far links without the receiver's shadowing factor"),
    Mutant("cell_list_own_cell_only", "cosim/deployment.py",
           "for ix in range(max(cx - 1, 0), min(cx + 2, gx)):",
           "for ix in range(max(cx, 0), min(cx + 1, gx)):",
           "the placement looks only at its own column of cells"),
    # the sub-band allocators, the sensing, MPR and RL on the sparse medium's neighbour graph
    Mutant("sisa_sparse_one_direction", "cosim/kernels/subband_sparse.py",
           "pair[t, k] = w_in + w_out", "pair[t, k] = w_in",
           "sparse SISA without the interference n causes (w[m, n, k])"),
    Mutant("sisa_sparse_dropped_once", "cosim/kernels/subband_sparse.py",
           "cost[k] += ((2 * others - near[k]) * dropped[e, n]",
           "cost[k] += ((others - near[k]) * dropped[e, n]",
           "sparse SISA counts the dropped subnetworks in one direction only"),
    Mutant("greedy_sparse_no_background", "cosim/kernels/subband_sparse.py",
           "load[k] += (placed[k] - near[k]) * dropped[e, i] / d",
           "load[k] += 0.0 * dropped[e, i] / d", "sparse greedy without the dropped links"),
    Mutant("colouring_sparse_heap_order", "cosim/kernels/subband_sparse.py",
           "pick[e, i, r] = index[e, i, order[e, i, best]]",
           "pick[e, i, r] = index[e, i, best + 1]",
           "sparse colouring picks the slot in heap order, not the strongest"),
    Mutant("sensing_sparse_no_background", "cosim/kernels/subband_sparse.py",
           "h = mean[k] / n_n * dropped[e, n]", "h = 0.0 * dropped[e, n]",
           "sensed interference (and RL's) without the dropped links' background"),
    Mutant("rl_sparse_restart_old_lists", "cosim/rl/stepper.py",
           "self.medium.index[e] = fresh.medium.index[0]",
           "self.medium.index[e] = self.medium.index[e]",
           "an RL episode restarted in place keeps the old episode's neighbour lists"),
    Mutant("view_sparse_sinr_wrong_slot", "cosim/schemes/base.py",
           "10.0 * np.log10(p_k * gain[:, :, 0, :] / heard)",
           "10.0 * np.log10(p_k * gain[:, :, 1, :] / heard)",
           "the view's sparse sub-band SINR with an interferer's gain as the signal"),
    # plugins on the sparse medium: the declared media, the refusal, the contract's helpers
    Mutant("media_default_sparse", "cosim/schemes/base.py",
           'MEDIA: ClassVar[tuple[str, ...]] = ("dense",)',
           'MEDIA: ClassVar[tuple[str, ...]] = ("dense", "sparse")',
           "a plugin that declares no media runs on the sparse medium (may misread its gains)"),
    Mutant("subband_media_builtin_parts_only", "cosim/schemes/subband.py",
           "refused = _media_refusal(role, name, registry.media(role, name), medium, role)",
           'refused = _media_refusal(role, name, ("dense", "sparse"), medium, role)',
           "a subband scheme's plugin allocator or power not asked for its media"),
    Mutant("media_declaration_unchecked", "cosim/registry.py",
           '    if role != "plant":\n        check_media(name, target)',
           '    if False:\n        check_media(name, target)',
           "a MEDIA that is no tuple of media names is accepted when the plugin loads"),
    Mutant("instance_media_by_import_path", "cosim/engine.py",
           "check_runnable(scenario, spec, None if instance is None else type(instance))",
           "check_runnable(scenario, spec)",
           "an instance's media read from its import path, not from its class"),
    Mutant("interferer_gain_no_background", "cosim/sparse_medium.py",
           "return kept + (medium.dropped[..., None] if kept.ndim == 3 else medium.dropped)",
           "return kept", "interferer_gain on the sparse medium without D_n"),
    Mutant("interferer_gain_with_own_link", "cosim/sparse_medium.py",
           "return medium.gain.sum(axis=1) - medium.direct", "return medium.gain.sum(axis=1)",
           "interferer_gain on the dense medium counts the own link"),
    Mutant("sparse_interferers_with_own_slot", "cosim/sparse_medium.py",
           "return self.index[:, :, 1:], self.gain[:, :, 1:]",
           "return self.index[:, :, :-1], self.gain[:, :, :-1]",
           "the kept interferers include the own link and lose the last slot"),
    Mutant("sparse_heard_without_noise", "cosim/sparse_medium.py",
           "p_k, float(self.noise_mw), out)", "p_k, 0.0, out)",
           "the sparse medium's heard interference for plugins without the noise"),
    Mutant("mpr_sparse_no_price", "cosim/schemes/mpr_kernel.py",
           "                price[a] = cost", "                price[a] = 0.0",
           "sparse MPR ignores the interference it causes outside its neighbourhood"),
    Mutant("mpr_sparse_outside_unheard", "cosim/schemes/mpr_kernel.py",
           "nz[a] = noise_mw + outside", "nz[a] = noise_mw",
           "sparse MPR hears nothing from outside its neighbourhood"),
    # moving subnetworks on the sparse medium: the kept gains, the refresh, its interval
    Mutant("moving_lists_never_refreshed", "cosim/moving_lists.py",
           "        if self.updates % self.refresh.updates == 0:", "        if False:",
           "the moving lists and D_n kept from t = 0 (only the kept gains move)"),
    Mutant("moving_kept_shadow_one_end", "cosim/kernels/moving_lists.py",
           "                                       zt + zr, lfc, s_los, s_nlos)",
           "                                       2.0 * zr, lfc, s_los, s_nlos)",
           "the kept links' shadowing between refreshes from the receiver's map value only"),
    Mutant("moving_dropped_summed_over_episodes", "cosim/kernels/moving_lists.py",
           "    row = np.zeros(n_n)  # this episode's dropped sums\n    for e in range(e_n):\n"
           "        fresh[:, :] = -1\n        fresh_large[:, :] = 0.0\n        count[:] = 0\n"
           "        row[:] = 0.0\n",
           "    row = np.zeros(n_n)  # this episode's dropped sums\n    for e in range(e_n):\n"
           "        fresh[:, :] = -1\n        fresh_large[:, :] = 0.0\n        count[:] = 0\n",
           "the dropped sums of a refresh not reset between the episodes of a batch"),
    Mutant("moving_slots_reshuffled", "cosim/kernels/moving_lists.py",
           "        if m >= 0 and where[m] > 0:  # still kept: the same slot, its new gain",
           "        if False:", "a link kept on at a refresh loses its slot (and its fading)"),
    Mutant("refresh_margin_not_halved", "cosim/moving_lists.py",
           "margin * math.log(10.0) / (2.0 * STEEPEST_DB_PER_DECADE)",
           "margin * math.log(10.0) / STEEPEST_DB_PER_DECADE",
           "the refresh margin given to each of the two links instead of shared"),
    Mutant("refresh_closing_one_end", "cosim/moving_lists.py",
           "    step = 2.0 * mob.speed_mps * mob.update_ms * 1e-3",
           "    step = mob.speed_mps * mob.update_ms * 1e-3",
           "the refresh interval with one moving end instead of two"),
    Mutant("refresh_radius_without_k_plus_1", "cosim/moving_lists.py",
           "density = math.sqrt((k + 1) * width * height / (math.pi * dep.subnetworks))",
           "density = math.sqrt(k * width * height / (math.pi * dep.subnetworks))",
           "the lists' radius holding k instead of k + 1 transmitters"),
    # subnetwork classes (deployment.classes)
    Mutant("class_period_ignored", "cosim/engine.py",
           "period, bits = self.setup.period, self.plant_bits",
           "period, bits = np.full_like(self.setup.period, self.sc.traffic.period_ms), "
           "self.plant_bits", "every class senses at traffic.period_ms, not its own period"),
    Mutant("class_packet_ignored", "cosim/engine.py",
           "else 8.0 * setup.packet_bytes  # each plant's packet size in bits",
           "else np.full((e, n), self.packet_bits)",
           "every class sends traffic.packet_bytes, not its own packets"),
    Mutant("class_plant_first", "cosim/engine.py",
           "self.model_vec = np.ascontiguousarray(vecs[setup.classes])",
           "self.model_vec = np.ascontiguousarray(vecs[np.zeros_like(setup.classes)])",
           "every subnetwork steps the first class's plant"),
    # the first seven: noise, rate, gain, cost, CICA, self-interference, age
    Mutant("noise_x1.5", "cosim/kernels/medium.py",
           "cnt = record_sender(plant_f, idx, e, n, cnt, signal / (heard + noise_mw))",
           "cnt = record_sender(plant_f, idx, e, n, cnt, signal / (heard + 1.5 * noise_mw))",
           "noise x 1.5 in the SINR"),
    Mutant("rate_x1.02", "cosim/kernels/medium.py",
           "bits[e, k] = bw * math.log2(1.0 + sinr) * dur",
           "bits[e, k] = 1.02 * bw * math.log2(1.0 + sinr) * dur", "Shannon rate x 1.02"),
    Mutant("lqr_gain_x1.01", "cosim/plant.py", "    return np.asarray(k)\n",
           "    return 1.01 * np.asarray(k)\n", "LQR gain K x 1.01"),
    Mutant("cost_R_x1.1", "cosim/kernels/plant.py", "ru[n] += rij * ui[n] * uj[n]",
           "ru[n] += 1.1 * rij * ui[n] * uj[n]", "R x 1.1 in the cost"),
    Mutant("cica_midpoint+1", "cosim/schemes/cica.py",
           "out[i] = p_max_mw * (1.0 / (1.0 + math.exp(-(k * (eta[i] - eta0)))))",
           "out[i] = p_max_mw * (1.0 / (1.0 + math.exp(-(k * (eta[i] - eta0 - 1.0)))))",
           "CICA midpoint eta0 + 1"),
    Mutant("self_interference_1pct", "cosim/kernels/medium.py",
           "heard = max(rec[n] - signal, 0.0) if interfere else 0.0",
           "heard = max(rec[n] - 0.99 * signal, 0.0) if interfere else 0.0",
           "1 % of a link's own signal counted as interference"),
    Mutant("age+1ms", "cosim/kernels/controller.py", "age += t - got_t[e, n]",
           "age += t - got_t[e, n] + 1", "the age metric + 1 ms"),
    # the radio
    Mutant("thermal_noise_nf", "cosim/radio.py", "10.0 ** (noise_figure_db / 10.0) * 1e3",
           "10.0 ** (noise_figure_db / 20.0) * 1e3", "noise figure taken as an amplitude"),
    Mutant("sinr_db_metric", "cosim/kernels/medium.py", "sdb += 10.0 * math.log10(sinr)",
           "sdb += 10.0 * math.log10(1.0 + sinr)", "mean SINR metric of 1 + SINR"),
    Mutant("subslot_duration", "cosim/engine.py", "1e-3 * uplink_ms / self.subslots,",
           "1e-3 * uplink_ms,", "a round-robin sub-slot drains a whole TTI"),
    # the downlink over the air and the age of information
    Mutant("downlink_gain_uplink_way", "cosim/kernels/downlink.py",
           "rec[n, k] += p * gain[e, n, m, k]", "rec[n, k] += p * gain[e, m, n, k]",
           "downlink interference through g[m, n] (AP m's sensor to AP n) instead of the "
           "reciprocal g[n, m] (AP m to actuator n)"),
    Mutant("downlink_noise_x2", "cosim/kernels/downlink.py",
           "sinr = signal / (interference + noise_mw)",
           "sinr = signal / (interference + 2.0 * noise_mw)", "the downlink's noise doubled"),
    Mutant("downlink_no_hold", "cosim/kernels/downlink.py",
           "        if not ok:  # lost: the actuator holds its force\n"
           "            plant_i[layout.GOT, e, n] = 0\n",
           "        if not ok:  # lost: the actuator holds its force\n",
           "a lost command applied anyway"),
    # the downlink on the sparse medium: the transposed lists, their background, the placed lists
    Mutant("downlink_sparse_no_background", "cosim/kernels/downlink.py",
           "rec[n, k] += mean[k] * dropped[e, n]", "rec[n, k] += 0.0 * dropped[e, n]",
           "the sparse downlink without the dropped access points' background"),
    Mutant("downlink_sparse_mean_over_senders", "cosim/kernels/downlink.py",
           "            mean[k] /= n_n\n        if transposed:",
           "            mean[k] /= max(count, 1)\n        if transposed:",
           "the downlink's background at the senders' mean power instead of over all N"),
    Mutant("downlink_sparse_no_own_slot", "cosim/kernels/downlink.py",
           "                for j in range(s_n):\n                    n = index[e, m, j]",
           "                for j in range(1, s_n):\n                    n = index[e, m, j]",
           "the transposed lists' scatter skips each sender's own link"),
    Mutant("downlink_sparse_lists_not_transposed", "cosim/engine.py",
           "                     placed is None)", "                     False)",
           "the uplink's lists read as the actuators' (g[m, n] instead of g[n, m])"),
    Mutant("downlink_sparse_evicted_not_counted", "cosim/kernels/neighbours.py",
           "        return weakest, gw", "        return -1, 0.0",
           "an interferer pushed out of a full list is missing from the transposed dropped sums"),
    Mutant("downlink_placed_keeps_weakest", "cosim/neighbours.py",
           "order = np.argsort(-off, axis=1, kind=\"stable\")",
           "order = np.argsort(off, axis=1, kind=\"stable\")",
           "the placed actuators keep their weakest access points"),
    Mutant("downlink_sparse_rl_restart_keeps_lists", "cosim/rl/stepper.py",
           "                mine[e] = theirs[0]", "                pass",
           "an RL slot restarted in place keeps the old episode's downlink lists"),
    Mutant("downlink_uplink_keeps_tti", "cosim/engine.py",
           "uplink_ms = TTI_MS * (1.0 - radio.downlink_share) if self.over_the_air else TTI_MS",
           "uplink_ms = TTI_MS", "over the air, the uplink still has the whole TTI"),
    Mutant("downlink_power_not_uplinks", "cosim/engine.py",
           "power = np.minimum(self.ul_power, self.dl_max_mw)", "power = self.dl_power",
           "downlink_power: uplink sends at the fixed downlink power"),
    Mutant("downlink_power_uncapped", "cosim/engine.py",
           "power = np.minimum(self.ul_power, self.dl_max_mw)", "power = self.ul_power",
           "downlink_power: uplink not capped at downlink_power_dbm"),
    Mutant("aoi_controller+1", "cosim/kernels/ages.py", "c = t - plant_i[GOT_TIME, e, n]",
           "c = t + 1 - plant_i[GOT_TIME, e, n]", "the controller's age one ms too old"),
    Mutant("aoi_actuator_is_controller", "cosim/kernels/ages.py",
           "a = t - plant_i[ACT_TIME, e, n]", "a = t - plant_i[GOT_TIME, e, n]",
           "the actuator's age taken from the controller's newest sample"),
    Mutant("actuators_at_the_sensors", "cosim/engine.py",
           "both = medium.gain if placed is None else placed", "both = medium.gain",
           "placed actuators' commands through the sensors' links"),
    Mutant("actuator_channel_is_the_uplinks", "cosim/episodes.py",
           "rng = generator(seed, ep, Stream.ACTUATOR_CHANNEL)",
           "rng = generator(seed, ep, Stream.CHANNEL)",
           "the actuators' links drawn with the uplink's LOS, shadowing and fading draws"),
    Mutant("hall_map_instant_cost", "cosim/hall_recording.py",
           "colours = cost_colours(running[frames], fallen)",
           "colours = cost_colours(eta[frames], fallen)",
           "the hall map coloured by the ms's cost instead of the running mean"),
    Mutant("class_sinr_first_class", "cosim/kernels/classes.py", "c = classes[e, n]", "c = 0",
           "every transmission's SINR counted in the first class"),
    Mutant("aoi_class_of_neighbour", "cosim/kernels/ages.py", "k = cls[e, n]",
           "k = cls[e, (n + 1) % n_n]", "each plant's ages counted in its neighbour's class"),
    Mutant("aoi_class_mean_off_by_one", "cosim/results.py",
           "float(np.arange(len(c)) @ c / total)", "float(np.arange(1, len(c) + 1) @ c / total)",
           "a class's mean age counted from 1 ms"),
    Mutant("aoi_p99_nearest", "cosim/results.py",
           "return float(v_lo + (pos - lo) * (v_hi - v_lo))", "return float(v_hi)",
           "the ages' p99 without numpy's interpolation"),
    # the buffers
    Mutant("drain_backlog", "cosim/kernels/buffers.py",
           "backlog = plant_f[HEAD_BITS, e, n] + (queued - 1) * pbits",
           "backlog = plant_f[HEAD_BITS, e, n] + queued * pbits",
           "one packet too many in the backlog"),
    Mutant("fifo_deliver_oldest", "cosim/kernels/buffers.py",
           "newest = head + done - 1  # < 2 cap: a wrap is one subtraction",
           "newest = head", "the oldest completed packet delivered instead of the newest"),
    Mutant("fifo_drop_newest", "cosim/kernels/buffers.py", "head = plant_i[HEAD, e, n] + 1",
           "head = plant_i[HEAD, e, n] + 0", "a full buffer overwrites its newest packet"),
    # the plant and controller
    Mutant("euler_B", "cosim/plant.py", "return np.eye(ac.shape[0]) + ac * ts, bc * ts",
           "return np.eye(ac.shape[0]) + ac * ts, bc * ts * 1.01", "B x 1.01"),
    Mutant("zoh_B_euler", "cosim/plant.py",
           "return np.array(ms[:, :n]), np.array(ms[:, n:])  # contiguous, as python-control",
           "return np.array(ms[:, :n]), ts * bc  # contiguous, as python-control",
           "the zero-order hold's B replaced by Euler's B_c Ts"),
    Mutant("dlqr_R_x1.01", "cosim/plant.py", "return sla.solve(b.T @ x @ b + r, b.T @ x @ a + s.T)",
           "return sla.solve(b.T @ x @ b + 1.01 * r, b.T @ x @ a + s.T)",
           "R x 1.01 in the discrete LQR gain (not in the Riccati solution)"),
    Mutant("force_clip", "cosim/kernels/controller.py",
           "u = -bound if u < -bound else (bound if u > bound else u)",
           "u = -bound if u < -bound else u", "the force not clipped from above"),
    Mutant("wrap_angle", "cosim/kernels/plant.py",
           "nxt[wrap, n] = _mod(nxt[wrap, n] + np.pi, 2.0 * np.pi) - np.pi",
           "nxt[wrap, n] = _mod(nxt[wrap, n], 2.0 * np.pi)", "angle wrapped into [0, 2 pi)"),
    # the channel draws
    Mutant("path_loss_slope", "cosim/channel.py",
           "return 31.84 + 21.5 * np.log10(d) + 19.0 * np.log10(fc_ghz)",
           "return 31.84 + 21.0 * np.log10(d) + 19.0 * np.log10(fc_ghz)", "LOS slope 21.0"),
    Mutant("shadowing_scale", "cosim/channel.py",
           "scale = (1.0 - rho) / (np.sqrt(2.0) * np.sqrt(1.0 + rho))",
           "scale = (1.0 - rho) / np.sqrt(1.0 + rho)", "shadowing sqrt(2) too large"),
    Mutant("static_fading_power", "cosim/channel.py",
           "h = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2.0)",
           "h = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / 1.5",
           "static Rayleigh fading of mean power 0.89"),
    Mutant("jakes_rho", "cosim/fading.py",
           "return float(j0(2.0 * np.pi * doppler_hz * interval_s))",
           "return float(j0(np.pi * doppler_hz * interval_s))", "Jakes' rho of half the Doppler"),
    Mutant("ar1_innovation", "cosim/kernels/fading.py",
           "a = rho * hr[e, m, n] + innov * wc.real", "a = rho * hr[e, m, n] + wc.real",
           "AR(1) innovation not scaled (real part)"),
    # the noises
    Mutant("measurement_noise", "cosim/episodes.py",
           "self.lower, self.width = -scale, scale - (-scale)",
           "self.lower, self.width = -scale, scale", "measurement noise U[-a, 0)"),
    Mutant("process_noise", "cosim/episodes.py", "return g.normal(0.0, scale, shape)",
           "return g.normal(0.0, 1.1 * scale, shape)", "process noise std x 1.1"),
    # the thresholds and the summary
    Mutant("theta_threshold", "cosim/kernels/plant.py", "if v > threshold:",
           "if v > 1.01 * threshold:", "failure thresholds x 1.01"),
    # any linear plant: several inputs, the cross terms of R, the states the tests watch
    Mutant("first_input_only", "cosim/kernels/controller.py", "for i in range(nu):\n",
           "for i in range(min(nu, 1)):\n", "only the first input is computed"),
    Mutant("input_coupling", "cosim/kernels/plant.py", "bij = model[ob + nu * i + j]",
           "bij = model[ob + nu * i + j] if j == 0 else 0.0", "B's later columns ignored"),
    Mutant("failure_state", "cosim/plant.py",
           "return tuple((names.index(s), v) for s, v in cfg.failure_thresholds(metrics))",
           "return tuple((0, v) for s, v in cfg.failure_thresholds(metrics))",
           "every failure test watches state 0"),
    Mutant("per_state_spread", "cosim/episodes.py", "if len(set(values)) == 1:",
           "if True:", "the first state's spread and noise for all"),
    Mutant("failure_rate_min", "cosim/results.py",
           "float(self.exceed.sum(axis=0).max() / samples)",
           "float(self.exceed.sum(axis=0).min() / samples)",
           "failure rate min instead of max"),
    Mutant("p99", "cosim/results.py", '"p99_mean_lqr": float(np.percentile(m, 99)),',
           '"p99_mean_lqr": float(np.percentile(m, 99, method="lower")),',
           "p99 without interpolation"),
    Mutant("median", "cosim/results.py", '"median_mean_lqr": float(np.median(m)),',
           '"median_mean_lqr": float(np.percentile(m, 49)),', "median as the 49th percentile"),
    # the schemes
    Mutant("mpr_powers", "cosim/schemes/mpr.py",
           "return Allocation(np.where(active, np.exp(q), 0.0), active)",
           "return Allocation(np.where(active, 0.9 * np.exp(q), 0.0), active)",
           "MPR transmits 10 % below its optimum"),
    # sub-bands
    Mutant("subband_no_split", "cosim/kernels/subband_medium.py",
           "share[n] = power[e, n] / band_count(mask[e, n], k_n)", "share[n] = power[e, n]",
           "the power not split over the used sub-bands"),
    Mutant("subband_cross_channel", "cosim/kernels/subband_medium.py",
           "                    if (used[e, m] >> k) & 1:\n                        for n in",
           "                    if True:\n                        for n in",
           "interference from every sub-band, not the co-channel set only"),
    Mutant("subband_noise_full_band", "cosim/engine.py",
           "noise = noise_power_mw(radio.subband_hz, radio.noise_figure_db, radio.temperature_k)",
           "noise = noise_power_mw(radio.bandwidth_hz, radio.noise_figure_db, radio.temperature_k)",
           "the noise of the whole band on each sub-band"),
    Mutant("sisa_ties_highest", "cosim/allocators.py", "if cost[k] < cost[best]:",
           "if cost[k] <= cost[best]:", "SISA's ties to the highest sub-band"),
    # the counter-based fading and the moving factory
    Mutant("counter_innovation_unscaled", "cosim/kernels/fading.py", "    s = 1.0 / math.sqrt(2.0)",
           "    s = 1.0", "CN(0, 2) innovations instead of CN(0, 1)"),
    Mutant("ar1_redo_skipped", "cosim/kernels/fading.py",
           "n_links += missed[i] != 0",
           "n_links += missed[i] > 3",
           "the AR(1) kernel keeps the fast path's candidates where the ziggurat missed"),
    Mutant("box_muller_no_reflection", "cosim/kernels/counter_rng.py",
           "    re = sine if swap else cosine", "    re = cosine if swap else cosine",
           "the Box-Muller phase loses its diagonal reflection: four octants twice, four never"),
    Mutant("box_muller_log_low_part", "cosim/kernels/elementary.py",
           "(s * (hfsq + r) + dk * _LN2_LO)", "(s * (hfsq + r))",
           "the logarithm drops the low part of k ln 2 (an error of k 1.9e-10)"),
    Mutant("box_muller_radius_unsquared", "cosim/kernels/counter_rng.py",
           "    radius = math.sqrt(-log_positive(u))", "    radius = -log_positive(u)",
           "the radius is -ln u instead of its square root: |w|^2 is not Exp(1)"),
    Mutant("box_muller_ar1_parts_crossed", "cosim/kernels/fading.py",
           "            xi = r * hi[i] + q * b", "            xi = r * hi[i] + q * a",
           "the imaginary part of h takes the real part's innovation"),
    Mutant("ar1_second_look_wrong_candidate", "cosim/kernels/counter_rng.py",
           "half2 = bits(key2, gamma2, base + uint64(1)) >> uint64(32)",
           "half2 = bits(key2, gamma2, base + uint64(2)) >> uint64(32)",
           "the second look takes its second candidate from the wrong retry counter"),
    Mutant("wedge_bounds_cubic_term", "cosim/kernels/counter_rng.py",
           "0.5 + u * (1.0 / 6.0 + u", "0.5 + u * (1.0 / 5.0 + u",
           "the exp bounds of the second look from a wrong polynomial"),
    Mutant("ziggurat_wedge_skipped", "cosim/kernels/counter_rng.py",
           "        if _ZF[idx] + u * (_ZF[idx - 1] - _ZF[idx]) < math.exp(-0.5 * x * x):",
           "        if True:",
           "every wedge candidate accepted"),
    Mutant("mobile_rho_one_end", "cosim/fading.py",
           "    return jakes_correlation(f_d, interval_s) ** 2",
           "    return jakes_correlation(f_d, interval_s)",
           "Jakes' correlation of one moving end instead of both (Akki-Haber)"),
    Mutant("map_not_normalised", "cosim/kernels/mobility.py", "    return z / math.sqrt(var)",
           "    return z", "the interpolated shadowing map without its variance correction"),
    Mutant("shadow_one_end", "cosim/kernels/mobility.py", "z_tx[m] + z_rx[n], lfc",
           "2.0 * z_rx[n], lfc", "link shadowing from the receiver's map value only"),
    Mutant("los_flipped", "cosim/kernels/mobility.py", "dist[n] < los_until[e, m, n]",
           "dist[n] > los_until[e, m, n]", "moving links LOS beyond their threshold distance"),
    Mutant("too_close_own_column", "cosim/kernels/mobility.py",
           "        for ix in range(max(cx - 1, 0), min(cx + 2, gx)):",
           "        for ix in range(max(cx, 0), min(cx + 1, gx)):",
           "the minimum-distance check looks only at its own column of cells"),
    Mutant("wall_keeps_heading", "cosim/kernels/mobility.py",
           "                heading[e, n] = 2.0 * math.pi * unit(bits(key, gamma, c))",
           "                heading[e, n] = heading[e, n]", "no new heading at a wall"),
    # the measured feedback of a scheme's view, and the check of its decisions
    Mutant("feedback_age+1", "cosim/schemes/base.py",
           'return (self.t - self._state("age_ms").got_time).astype(float)',
           'return (self.t + 1 - self._state("age_ms").got_time).astype(float)',
           "the age of information one ms too old"),
    Mutant("feedback_delivered_total", "cosim/engine.py",
           "view.delivered_last = st.delivered - delivered_before",
           "view.delivered_last = st.delivered.copy()",
           "delivered since the start instead of in the previous TTI"),
    Mutant("feedback_sinr_linear", "cosim/schemes/base.py",
           "return np.where(sinr > 0, 10.0 * np.log10(np.where(sinr > 0, sinr, 1.0)), np.nan)",
           "return np.where(sinr > 0, sinr, np.nan)", "the last SINR in linear units, not dB"),
    Mutant("feedback_lost_kept", "cosim/engine.py", "                st.lost[:] = 0\n",
           "", "a lost packet stays flagged after its TTI"),
    Mutant("check_pmax_off", "cosim/schemes/base.py",
           "if (p > p_max_mw * (1 + 1e-12)).any():", "if (p > 10 * p_max_mw).any():",
           "powers up to 10 Pmax accepted"),
    # the thin trace of a large hall's recording
    Mutant("thin_trace_power_late", "cosim/engine.py",
           "                power = np.maximum(power, np.where(tx, alloc.power_mw, 0))\n"
           "                if tr.thin:\n                    continue\n",
           "                if tr.thin:\n                    continue\n"
           "                power = np.maximum(power, np.where(tx, alloc.power_mw, 0))\n",
           "a thin trace records no transmit power"),
    Mutant("hall_full_trace", "cosim/recording.py",
           '"thin" if scenario.deployment.subnetworks > HALL_SUBNETWORKS else True',
           'True', "a large hall re-simulated with the full trace"),
    # the memory a batch takes (cosim/limits.py)
    Mutant("batch_bytes_without_maps", "cosim/limits.py",
           "(8 * nx * ny if moving else 0)", "0",
           "a moving batch's shadowing maps left out of its memory estimate"),
    Mutant("batch_bytes_ar1_state_once", "cosim/limits.py",
           "return k * (16 + 16 + (2 * 16 * FADING_CHUNK if stream else 0))",
           "return k * (16 + (2 * 16 * FADING_CHUNK if stream else 0))",
           "the AR(1) state or one of the two gain buffers left out"),
    # what a result was made with
    Mutant("made_with_ignores_blas", "cosim/provenance.py",
           'groups: tuple[str, ...] = ("python", "packages", "blas")) -> list[str]:',
           'groups: tuple[str, ...] = ("python", "packages")) -> list[str]:',
           "another BLAS kernel not named as a difference"),
    Mutant("made_with_one_version", "cosim/provenance.py",
           '"packages": {name: _version(name) for name in PACKAGES},',
           '"packages": {name: _version("numpy") for name in PACKAGES},',
           "every package recorded with numpy's version"),
]


def anchor_count(text: str, old: str) -> int:
    return text.count(old)


def check_anchors(mutants: list[Mutant], root: Path) -> None:
    """Every anchor inside cosim/ and found exactly once, else a loud error."""
    bad = []
    for m in mutants:
        if not m.path.startswith("cosim/"):
            bad.append(f"{m.name}: {m.path} is outside cosim/")
            continue
        path = root / m.path
        n = anchor_count(path.read_text(), m.old) if path.is_file() else -1
        if n != 1:
            where = "file missing" if n < 0 else f"anchor found {n} times"
            bad.append(f"{m.name}: {m.path}: {where}: {m.old!r}")
    if bad:
        raise SystemExit("tools/mutate.py: stale mutants (update the list):\n  " +
                         "\n  ".join(bad))


def copy_tree(dst: Path) -> None:
    ignore = shutil.ignore_patterns(".git", "__pycache__", "*.egg-info", ".venv", "runs",
                                    ".pytest_cache", ".ruff_cache", ".ci", "results", "docs")
    for name in ("cosim", "tests", "viz", "scenarios", "sweeps", "constraints"):
        if (ROOT / name).exists():
            shutil.copytree(ROOT / name, dst / name, ignore=ignore)
    shutil.copy2(ROOT / "pyproject.toml", dst / "pyproject.toml")
    for density in ("n25", "n30", "n35"):  # the committed runs K = 1 and provenance tests read
        if (ROOT / "results" / density).exists():
            shutil.copytree(ROOT / "results" / density, dst / "results" / density)


def run_tests(tree: Path, tests: list[str], env: dict[str, str], timeout: float
              ) -> tuple[bool, str]:
    """(all passed, first failing test or the tail of the output)."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    try:
        r = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, f"timeout after {timeout:.0f} s (counted as killed)"
    if r.returncode == 0:
        return True, ""
    failed = re.findall(r"^FAILED (\S+)", r.stdout, flags=re.M)
    errors = re.findall(r"^ERROR (\S+)", r.stdout, flags=re.M)
    if failed or errors:
        return False, (failed or errors)[0]
    tail = (r.stdout.strip().splitlines() or r.stderr.strip().splitlines() or ["?"])[-1]
    return False, f"exit code {r.returncode} ({tail})"  # a crash (e.g. out-of-bounds write)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="mutants to run (default: all)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--tests", nargs="+", default=TESTS, help="test files to run")
    ap.add_argument("--timeout", type=float, default=900.0, help="per mutant, seconds")
    args = ap.parse_args(argv)
    check_anchors(MUTANTS, ROOT)
    if args.list:
        for m in MUTANTS:
            print(f"{m.name:24s} {m.path:30s} {m.what}")
        return 0
    chosen = [m for m in MUTANTS if not args.names or m.name in args.names]
    unknown = set(args.names) - {m.name for m in MUTANTS}
    if unknown:
        raise SystemExit(f"tools/mutate.py: unknown mutants: {', '.join(sorted(unknown))}")
    tests = [t for t in args.tests if not EXCLUDED.search(t)]
    if tests != args.tests:
        print(f"left out (engine-against-engine/golden): "
              f"{sorted(set(args.tests) - set(tests))}")
    with tempfile.TemporaryDirectory(prefix="cosim-mutate-") as tmp:
        tree = Path(tmp) / "tree"
        copy_tree(tree)
        env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_CACHE_DIR": str(Path(tmp) / "nb"),
               "PYTHONDONTWRITEBYTECODE": "1"}
        ok, why = run_tests(tree, tests, env, args.timeout)  # the unmutated tree must pass
        if not ok:
            raise SystemExit(f"tools/mutate.py: the unmutated tree fails: {why}")
        killed = 0
        for m in chosen:
            path = tree / m.path
            original = path.read_text()
            path.write_text(original.replace(m.old, m.new, 1))
            start = time.monotonic()
            # a cache of its own: a kernel that inlines a function of another module is
            # cached under its own file's stamp, so a shared cache would hand a later mutant
            # the previous mutant's compiled code
            fresh = {**env, "NUMBA_CACHE_DIR": str(Path(tmp) / f"nb-{m.name}")}
            try:
                passed, why = run_tests(tree, tests, fresh, args.timeout)
                if why.startswith("exit code -"):  # a crash: name the test that reaches it
                    checked = {**fresh, "NUMBA_BOUNDSCHECK": "1",
                               "NUMBA_CACHE_DIR": str(Path(tmp) / f"nb-{m.name}-checked")}
                    _, named = run_tests(tree, tests, checked, args.timeout)
                    why = f"{why}; with numba's bounds checks: {named}"
            finally:
                path.write_text(original)
            killed += not passed
            verdict = "SURVIVED" if passed else f"killed by {why}"
            print(f"{m.name:24s} {verdict}  ({time.monotonic() - start:.0f} s)", flush=True)
    print(f"{killed} of {len(chosen)} mutants killed")
    return 0 if killed == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
