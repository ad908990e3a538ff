"""CICA in plain numpy: the paper's logistic power on the plant's cost, as a plugin scheme.

    p = Pmax / (1 + exp(-k (eta - eta0)))        (Abode et al., eq. (8))
"""

from dataclasses import dataclass

import numpy as np

from cosim import Allocation, Param, Policy, Scheme, SlotView


@dataclass(frozen=True)
class NumpyCicaPolicy(Policy):
    """k and eta0, tuned by `cosim tune --scheme <name>` over these ranges."""

    k: float
    eta0: float

    kind = "numpy_cica"
    PARAMS = (Param("k", (0.0, 1.0), lambda v: v > 0, "must be > 0", "slope", open_low=True),
              Param("eta0", (0.0, 200.0), lambda v: v >= 0, "must be >= 0", "midpoint"))


class NumpyCica(Scheme):
    MEDIA = ("dense", "sparse")  # reads the plants' costs, no gains
    PARAMS = {"k": (float, 0.12, lambda v: v > 0, "must be > 0"),
              "eta0": (float, 56.0, lambda v: v >= 0, "must be >= 0")}
    POLICY = NumpyCicaPolicy

    def allocate(self, view: SlotView) -> Allocation:
        k, eta0 = self.params["k"], self.params["eta0"]
        power = view.p_max_mw / (1.0 + np.exp(-k * (view.eta_plant - eta0)))
        return Allocation(power, view.nonempty)
