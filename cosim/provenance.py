"""What a result was made with: the versions of the libraries whose arithmetic it depends on,
and the BLAS kernel they picked on this machine.

A run is bit for bit a function of (scenario, seed) only for one set of these: another
OpenBLAS kernel changes the last bits of the LQR gain (the DARE solve), another numpy or numba
build may change those of a transcendental function (docs/reproducibility.md). Saved results
record [`made_with`][cosim.provenance.made_with] (``summary.json``, the sweep stores),
``constraints/results.txt`` reinstalls the versions the committed results were made with, and
[`differences`][cosim.provenance.differences] names what differs between a record and this
installation in one line.
"""

from __future__ import annotations

import platform
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGES = ("cosim", "numpy", "scipy", "numba", "llvmlite", "simpy", "control")
"""The distributions whose versions a result records: those whose arithmetic the engine runs
(numpy, scipy's LAPACK, numba/llvmlite's compiled kernels) and the model (cosim, simpy)."""


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def blas_kernels() -> dict[str, str]:
    """Each loaded OpenBLAS (or other BLAS) by the package that ships it -> ``"<library>
    <version> <kernel>"``, e.g. ``{"scipy": "openblas 0.3.30 Haswell"}``; empty when
    threadpoolctl cannot see them."""
    import numpy  # noqa: F401 - load the BLAS libraries before asking for them
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info

    out = {}
    for lib in threadpool_info():
        if lib.get("user_api") != "blas":
            continue
        owner = Path(lib.get("filepath", "")).parent.name.removesuffix(".libs") or "?"
        out[owner] = " ".join(str(lib.get(k, "?")) for k in ("internal_api", "version",
                                                             "architecture"))
    return out


def made_with() -> dict[str, Any]:
    """This installation: Python, the [`PACKAGES`][cosim.provenance.PACKAGES] versions, the BLAS
    kernels, the CPU architecture."""
    return {"python": platform.python_version(), "machine": platform.machine(),
            "packages": {name: _version(name) for name in PACKAGES},
            "blas": blas_kernels()}


def differences(recorded: Mapping[str, Any], current: Mapping[str, Any] | None = None,
                groups: tuple[str, ...] = ("python", "packages", "blas")) -> list[str]:
    """What differs between a ``recorded`` [`made_with`][cosim.provenance.made_with] and ``current``
    (default: this installation) in ``groups``, as ``"numpy 2.4.6 -> 2.5.0"`` items; empty when they
    agree."""
    current = made_with() if current is None else current
    out = []
    if "python" in groups and recorded.get("python") != current.get("python"):
        out.append(f"python {recorded.get('python')} -> {current.get('python')}")
    for group in ("packages", "blas"):
        if group not in groups:
            continue
        was, now = recorded.get(group) or {}, current.get(group) or {}
        for name in sorted(set(was) | set(now)):
            if was.get(name) != now.get(name):
                out.append(f"{name} {was.get(name, 'absent')} -> {now.get(name, 'absent')}")
    return out
