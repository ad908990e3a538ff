"""PPO (Stable-Baselines3) on cosim's parameter-sharing view, trained for a wall-clock budget
and evaluated on the Table II protocol beside CICA, fixed power and MPR.

One policy is shared by every subnetwork (:class:`cosim.rl.SubnetworkVecEnv`: each
sub-environment is one agent, ``num_envs = episodes x N``) and sees only its agent's local
features, scaled for the network (:func:`features`). Its action is one of ``--levels`` power
levels evenly spaced in dBm from ``--p-min-dbm`` to Pmax (0 dBm). The training reward is
minus ln(1 + LQR cost) minus ``--power-penalty`` per mW (default 1), half its own, half its
episode's mean (``--team-reward 0.5``; 1: the team's mean alone, 0: its own); training
episodes use their own seed (``--train-seed``), never the evaluation's. The defaults come
from four-minute pilots on this machine (20 evaluation episodes each): with 128-step
rollouts and lr 3e-4 the team reward alone stayed near the uniform start, and own or
half-team rewards with 0.5 or 2 per mW learned coarser curves (3.5-3.7 % fallen) than 32-step
rollouts with lr 1e-3 (1.7 %). Evaluation: the deterministic policy on the
scenario's episodes and seed (500 x 4000 steps, seed 2024 for n30.yaml), every episode to the
horizon, its Table II row from the engine's own accumulators (:mod:`cosim.rl.evaluate`), and
CICA, fixed and MPR from :func:`cosim.engine.simulate` on the same episodes.

Writes into ``--out``: ``ppo_model.zip``, ``train_log.csv``, ``summary.csv``,
``summary.json``, ``power_vs_cost.csv`` (the learned power's percentiles per bin of observed
LQR cost, over every 50th step of the evaluation) and ``ppo_power_vs_cost.png`` (those beside
the CICA curve), and ``README.md`` with the command.
Needs the ``rl`` extra (``pip install -e ".[rl]"``).

    nice -n 5 python examples/train_ppo.py --minutes 30 --out results/rl
"""

from __future__ import annotations

import argparse
import csv
import json
import shlex
import sys
import time
from pathlib import Path

import numpy as np


def features(obs: np.ndarray, noise_dbm: float, buffer: int) -> np.ndarray:
    """The policy's input from the observation [n, F] (cosim.rl.observe): ln(1 + cost),
    ln(1 + age ms), queue / L, SINR dB / 10 and (heard interference plus noise - noise) dB / 10
    per sub-band: each of order 1, the cost's heavy tail compressed."""
    out = np.empty(obs.shape, dtype=np.float32)
    out[:, 0] = np.log1p(obs[:, 0])
    out[:, 1] = np.log1p(obs[:, 1])
    out[:, 2] = obs[:, 2] / buffer
    out[:, 3] = obs[:, 3] / 10.0
    out[:, 4:] = (obs[:, 4:] - noise_dbm) / 10.0
    return out


ROW = ("scheme", "p99_mean_lqr", "median_mean_lqr", "mean_mean_lqr", "fallen_share",
       "failure_rate", "mean_sinr_db", "delivered_share", "mean_age_ms")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="scenarios/n30.yaml")
    p.add_argument("--out", default="results/rl")
    p.add_argument("--minutes", type=float, default=30.0, help="training budget (wall clock)")
    p.add_argument("--train-episodes", type=int, default=50, help="episodes stepped together")
    p.add_argument("--train-horizon", type=int, default=1000, help="ms per training episode")
    p.add_argument("--train-seed", type=int, default=1)
    p.add_argument("--levels", type=int, default=9)
    p.add_argument("--p-min-dbm", type=float, default=-40.0)
    p.add_argument("--team-reward", type=float, default=0.5, help="weight of the team mean")
    p.add_argument("--power-penalty", type=float, default=1.0, help="reward per mW")
    p.add_argument("--n-steps", type=int, default=32, help="steps per env per rollout")
    p.add_argument("--batch-size", type=int, default=8000, help="PPO minibatch")
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--ent-coef", type=float, default=0.01)
    p.add_argument("--threads", type=int, default=1,
                   help="torch threads (1: on a shared machine more threads spin and wait)")
    p.add_argument("--eval-episodes", type=int, help="default: the scenario's (500)")
    p.add_argument("--eval-batch", type=int, default=100)
    p.add_argument("--model", help="evaluate this saved model instead of training one")
    p.add_argument("--baselines", default="cica,fixed,mpr")
    args = p.parse_args(argv)

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from cosim import load_scenario, simulate
    from cosim.radio import noise_power_mw
    from cosim.rl import SubnetworkVecEnv
    from cosim.rl.evaluate import evaluate
    from cosim.rl.sb3 import SB3VecEnv

    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load_scenario(args.scenario)
    radio = sc.radio
    noise_dbm = 10 * np.log10(noise_power_mw(radio.subband_hz, radio.noise_figure_db,
                                             radio.temperature_k))
    buffer = sc.traffic.buffer_packets

    def transform(o: np.ndarray) -> np.ndarray:
        return features(o, noise_dbm, buffer)

    action = {"power_levels": args.levels, "p_min_dbm": args.p_min_dbm}
    if args.model:
        model = PPO.load(args.model, device="cpu")
        trained_s, timesteps = float("nan"), model.num_timesteps
    else:
        train = SubnetworkVecEnv(args.scenario, episodes=args.train_episodes,
                                 terminate_on_fall=False, reward="log_cost",
                                 team_reward=args.team_reward,
                                 power_penalty=args.power_penalty, **action,
                                 overrides=[f"horizon_steps={args.train_horizon}"])
        venv = SB3VecEnv(train, obs_transform=transform)
        model = PPO("MlpPolicy", venv, n_steps=args.n_steps, batch_size=args.batch_size,
                    n_epochs=args.epochs, learning_rate=args.lr, gamma=args.gamma,
                    ent_coef=args.ent_coef, seed=args.train_seed, device="cpu", verbose=0)
        log = open(out / "train_log.csv", "w", newline="")  # noqa: SIM115 - closed below
        writer = csv.writer(log)
        writer.writerow(["elapsed_s", "timesteps", "mean_reward", "mean_level"])
        deadline = time.monotonic() + 60.0 * args.minutes

        class Budget(BaseCallback):
            """Stops at the wall-clock budget; logs each rollout's mean reward and level."""

            def _on_rollout_end(self) -> None:
                buf = self.model.rollout_buffer
                writer.writerow([f"{time.monotonic() - start:.1f}", self.num_timesteps,
                                 f"{buf.rewards.mean():.5f}", f"{buf.actions.mean():.4f}"])
                log.flush()

            def _on_step(self) -> bool:
                return time.monotonic() < deadline

        start = time.monotonic()
        model.learn(total_timesteps=10**12, callback=Budget())
        trained_s, timesteps = time.monotonic() - start, model.num_timesteps
        log.close()
        model.save(out / "ppo_model.zip")
        print(f"trained {timesteps:,} agent-steps in {trained_s / 60:.1f} min", flush=True)

    samples: list[np.ndarray] = []
    step = [0]

    def policy(o: np.ndarray) -> np.ndarray:
        act, _ = model.predict(transform(o), deterministic=True)
        if step[0] % 50 == 0 and len(samples) < 200:  # (cost, level) pairs for the figure
            samples.append(np.stack([o[:, 0], act.astype(float)], axis=1))
        step[0] += 1
        return act

    t0 = time.monotonic()
    res = evaluate(sc, policy, "ppo", episodes=args.eval_episodes, batch=args.eval_batch,
                   **action)
    rows = [{**res.summary(), "scheme": "ppo"}]
    print(f"evaluated {rows[0]['episodes']} episodes in {time.monotonic() - t0:.0f} s",
          flush=True)
    for name in args.baselines.split(","):
        r = simulate(sc, name, episodes=args.eval_episodes)
        rows.append(r.summary())
    with open(out / "summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(ROW)
        for r in rows:
            w.writerow([r[k] for k in ROW])
    levels = SubnetworkVecEnv(sc, **action).parts.codec.levels_mw
    pairs = np.concatenate(samples)
    bins = binned(pairs[:, 0], 10 * np.log10(levels[pairs[:, 1].astype(int)]))
    write_bins(out / "power_vs_cost.csv", bins)
    meta = {"command": shlex.join([sys.executable.split("/")[-1], *sys.argv]),
            "scenario": args.scenario, "eval_episodes": rows[0]["episodes"],
            "eval_seed": sc.seed, "train_seconds": trained_s, "train_agent_steps": timesteps,
            "args": vars(args), "rows": rows}
    (out / "summary.json").write_text(json.dumps(meta, indent=1, default=float))
    plot(out / "ppo_power_vs_cost.png", bins, sc)
    write_readme(out, meta)
    for r in rows:
        print("  ".join(f"{k}={r[k]:.4g}" if isinstance(r[k], float) else f"{k}={r[k]}"
                        for k in ROW))
    return 0


def binned(cost: np.ndarray, power_dbm: np.ndarray, bins: int = 40) -> dict[str, np.ndarray]:
    """The learned power's 10 %, 50 % and 90 % points (dBm) over the decisions whose observed
    LQR cost falls in each of ``bins`` log-spaced bins (bins with >= 20 decisions)."""
    edges = np.logspace(np.log10(max(cost.min(), 1e-3)), np.log10(cost.max()) + 1e-9, bins + 1)
    rows = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (cost >= a) & (cost < b)
        if sel.sum() >= 20:
            rows.append([a, b, sel.sum(), *np.percentile(power_dbm[sel], [10, 50, 90])])
    t = np.array(rows)
    return {"cost_lo": t[:, 0], "cost_hi": t[:, 1], "decisions": t[:, 2], "p10_dbm": t[:, 3],
            "median_dbm": t[:, 4], "p90_dbm": t[:, 5]}


def write_bins(path: Path, bins: dict[str, np.ndarray]) -> None:
    np.savetxt(path, np.stack(list(bins.values()), axis=1), delimiter=",",
               header=",".join(bins), comments="", fmt="%.6g")


def plot(path: Path, bins: dict[str, np.ndarray], sc) -> None:
    """The learned power (median and 10-90 % band over the evaluation's decisions, binned by
    the observed LQR cost, :func:`binned`) beside the CICA curve of the scenario (paper
    eq. (8))."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cosim.schemes.cica import cica_power_dbm

    par = sc.scheme("cica").params
    mid = np.sqrt(bins["cost_lo"] * bins["cost_hi"])
    lo, med, hi = bins["p10_dbm"], bins["median_dbm"], bins["p90_dbm"]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.fill_between(mid, lo, hi, color="tab:orange", alpha=0.25, label="PPO, 10-90 %")
    ax.plot(mid, med, color="tab:orange", lw=2, label="PPO, median")
    eta = np.logspace(np.log10(bins["cost_lo"][0]), np.log10(bins["cost_hi"][-1]), 400)
    ax.plot(eta, cica_power_dbm(eta, par["k"], par["eta0"], sc.radio.p_max_dbm), color="k",
            lw=1.5, ls="--", label=f"CICA (k={par['k']:g}, eta0={par['eta0']:g})")
    ax.set_xscale("log")
    ax.set_xlabel("observed LQR cost eta (last ms)")
    ax.set_ylabel("transmit power (dBm)")
    ax.set_title(f"Learned power vs LQR cost, {sc.name}, evaluation decisions")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def write_readme(out: Path, meta: dict) -> None:
    lines = ["# PPO on the parameter-sharing view (examples/train_ppo.py)", "",
             "Made by:", "", f"    {meta['command']}", "",
             f"Training: {meta['train_agent_steps']:,} agent-steps in "
             f"{meta['train_seconds'] / 60:.1f} min (training seed {meta['args']['train_seed']}"
             f", {meta['args']['train_episodes']} episodes of "
             f"{meta['args']['train_horizon']} ms stepped together). Evaluation: "
             f"{meta['eval_episodes']} episodes of {meta['scenario']}, seed {meta['eval_seed']}"
             ", deterministic policy, every episode to the horizon.", "",
             "| scheme | p99 mean LQR | median | mean | fallen | FR | SINR dB | delivered |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in meta["rows"]:
        lines.append(f"| {r['scheme']} | {r['p99_mean_lqr']:.3g} | {r['median_mean_lqr']:.3g} "
                     f"| {r['mean_mean_lqr']:.3g} | {100 * r['fallen_share']:.2f} % "
                     f"| {r['failure_rate']:.3g} | {r['mean_sinr_db']:.1f} "
                     f"| {r['delivered_share']:.3f} |")
    lines += ["", "![learned power vs LQR cost](ppo_power_vs_cost.png)", ""]
    (out / "README.md").write_text("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
