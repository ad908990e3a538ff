"""What a tuning study yields: its Pareto front, the chosen (k*, eta0*) and the files about it.

Selection rule (paper Sec. III-B, last paragraph of "Proposed Solution"): of the non-dominated
trials (the Pareto front of f1, f2), take the one with the lowest 99th percentile of the
per-plant mean LQR cost; ties go to the earlier trial.

The learned policy is drawn as the paper's Fig. 2 draws it: the CICA power (paper eq. (10),
nu = Pmax) in dBm against eta, beside the paper's learned curve k = 0.12, eta0 = 56 (the
points of shared/paper/TPLQR.tex are that same logistic, to 5e-15 relative error).
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import yaml
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from optuna.trial import FrozenTrial, TrialState

from cosim.schemes.cica import cica_power_dbm
from cosim.tuning.study import TuneSetup, TuningError


def pareto_front(study: optuna.Study) -> list[FrozenTrial]:
    """The non-dominated complete trials of (f1, f2), ordered by f1."""
    return sorted(study.best_trials, key=lambda t: (t.values[0], t.number))


def select_lowest_p99(front: Sequence[FrozenTrial]) -> FrozenTrial:
    """The paper's rule: the trial of the front with the lowest p99 (then the lowest number)."""
    if not front:
        raise TuningError("the study has no complete trials yet")
    return min(front, key=lambda t: (t.user_attrs["p99"], t.number))


def yaml_float(v: float) -> str:
    """``repr`` of a float that a YAML 1.1 reader (PyYAML) reads back as that same float:
    PyYAML takes ``1e-05`` for a string, so the mantissa gets a ``.0``."""
    s = repr(float(v))
    if "e" in s and "." not in s.split("e")[0]:
        mantissa, exp = s.split("e")
        s = f"{mantissa}.0e{exp}"
    return s


def run_command(scenario_path: str, overrides: Sequence[str], scheme: str, k: float,
                eta0: float) -> str:
    """The ``cosim run`` line that evaluates (k, eta0) on the scenario (evaluation seed)."""
    tuned = (f"schemes.{scheme}.k", f"schemes.{scheme}.eta0")
    argv = ["cosim", "run", scenario_path]
    for o in overrides:
        if o.split("=", 1)[0].strip() not in tuned:
            argv += ["--set", o]
    argv += ["--schemes", scheme, "--set", f"schemes.{scheme}.k={yaml_float(k)}",
             "--set", f"schemes.{scheme}.eta0={yaml_float(eta0)}"]
    return shlex.join(argv)


policy_dbm = cica_power_dbm  # the CICA curve in dBm (eq. (10)), defined once in schemes/cica


def _row(t: FrozenTrial) -> dict[str, Any]:
    return {"trial": t.number, "k": t.params["k"], "eta0": t.params["eta0"],
            "f1_mean": t.values[0], "f2_max": t.values[1], "p99": t.user_attrs["p99"]}


def format_front(front: Sequence[FrozenTrial], chosen: FrozenTrial) -> str:
    """The Pareto front as a text table; ``*`` marks the chosen trial."""
    lines = [f"  {'trial':>5}  {'k':>10}  {'eta0':>9}  {'f1 (mean)':>11}  {'f2 (max)':>11}"
             f"  {'p99':>11}"]
    for t in front:
        r = _row(t)
        mark = "*" if t.number == chosen.number else " "
        lines.append(f"{mark} {r['trial']:>5}  {r['k']:>10.5f}  {r['eta0']:>9.3f}  "
                     f"{r['f1_mean']:>11.4g}  {r['f2_max']:>11.4g}  {r['p99']:>11.4g}")
    return "\n".join(lines)


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _save(fig: Figure, path: Path) -> None:
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    FigureCanvasAgg(fig)
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, path)


def plot_front(study: optuna.Study, front: Sequence[FrozenTrial], chosen: FrozenTrial,
               path: Path) -> None:
    """All complete trials in the (f1, f2) plane (log axes), the front, the chosen trial."""
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.add_subplot()
    ax.scatter([t.values[0] for t in done], [t.values[1] for t in done], s=12, c="0.65",
               label=f"trials ({len(done)})")
    ax.plot([t.values[0] for t in front], [t.values[1] for t in front], "o-", c="tab:blue",
            ms=5, label=f"Pareto front ({len(front)})")
    ax.plot([chosen.values[0]], [chosen.values[1]], "*", c="tab:red", ms=16,
            label=f"chosen: trial {chosen.number}, k={chosen.params['k']:.3g}, "
                  f"eta0={chosen.params['eta0']:.3g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("f1: mean of per-plant mean LQR cost")
    ax.set_ylabel("f2: max of per-plant mean LQR cost")
    ax.set_title(f"study {study.study_name}: Pareto front")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def plot_policy(k: float, eta0: float, paper_k: float, paper_eta0: float, p_max_dbm: float,
                eta_max: float, path: Path) -> None:
    """The learned CICA curve in dBm against eta beside the paper's (its Fig. 2)."""
    eta = np.linspace(0.0, eta_max, 2001)
    ours = policy_dbm(eta, k, eta0, p_max_dbm)
    paper = policy_dbm(eta, paper_k, paper_eta0, p_max_dbm)
    fig = Figure(figsize=(6.4, 3.6))
    ax = fig.add_subplot()
    ax.plot(eta, paper, c="tab:blue", lw=2, label=f"paper: k={paper_k:g}, eta0={paper_eta0:g}")
    ax.plot(eta, ours, c="tab:red", lw=2, ls="--", label=f"learned: k={k:.4g}, eta0={eta0:.4g}")
    low = max(-60.0, float(min(ours.min(), paper.min())))
    ax.set_ylim(low - 2.0, p_max_dbm + 2.0)
    ax.set_xlim(0.0, eta_max)
    ax.set_xlabel("eta (instantaneous LQR cost)")
    ax.set_ylabel("transmit power (dBm)")
    ax.set_title("CICA policy p = Pmax / (1 + exp(-k (eta - eta0)))")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def write_report(folder: Path, study: optuna.Study, setup: TuneSetup, front: list[FrozenTrial],
                 chosen: FrozenTrial, command: str, paper: dict[str, Any]) -> list[Path]:
    """Write ``chosen.yaml``, ``pareto.png`` and ``policy.png`` into ``folder`` (each file
    written whole, then renamed into place); returns their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    sc = setup.scenario
    data = {
        "study": study.study_name,
        "storage": setup.storage_url,
        "scheme": setup.scheme,
        "trial": chosen.number,
        "k": float(chosen.params["k"]),
        "eta0": float(chosen.params["eta0"]),
        "p99_training": float(chosen.user_attrs["p99"]),
        "f1_mean": float(chosen.values[0]),
        "f2_max": float(chosen.values[1]),
        "complete_trials": len(done),
        "selection": "lowest p99 on the Pareto front of (f1 mean, f2 max)",
        "training": {"scenario": sc.source, "subnetworks": sc.deployment.subnetworks,
                     "horizon_steps": sc.horizon_steps, "episodes": setup.episodes,
                     "seed": setup.train_seed, "k_range": list(setup.k_range),
                     "eta0_range": list(setup.eta0_range),
                     "startup_trials": setup.startup_trials,
                     "ei_candidates": setup.ei_candidates},
        "paper": {"k": paper["k"], "eta0": paper["eta0"]},
        "cosim_run": command,
        "pareto_front": [_row(t) for t in front],
    }
    paths = [folder / "chosen.yaml", folder / "pareto.png", folder / "policy.png"]
    _atomic_write_bytes(paths[0], yaml.safe_dump(data, sort_keys=False).encode())
    plot_front(study, front, chosen, paths[1])
    plot_policy(data["k"], data["eta0"], float(paper["k"]), float(paper["eta0"]),
                sc.radio.p_max_dbm, max(100.0, setup.eta0_range[1]), paths[2])
    return paths
