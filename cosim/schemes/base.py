"""What every power-control scheme is: a per-TTI (or per-sub-slot) power decision.

A scheme sees a :class:`SlotView` (time, which buffers hold data, the plants' costs,
and, for schemes allowed to know it, the channel) and returns an :class:`Allocation`:
the transmit power of every sensor and which ones transmit. The shared
:class:`~cosim.medium.RadioMedium` then resolves the interference.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from cosim.medium import RadioMedium
from cosim.policy import Policy
from cosim.schema import check, coerce


@dataclass
class SlotView:
    """What a scheme may look at when it decides the powers of one (sub-)slot.

    ``eta_plant`` is each plant's current instantaneous LQR cost; ``eta_controller``
    the cost the controller computes from the newest state it received. ``episodes`` and
    ``seed`` name the batch's episodes (for schemes with random draws of their own, from the
    episode's ``ALLOCATION`` stream).
    """

    t: int
    subslot: int
    nonempty: np.ndarray
    eta_plant: np.ndarray
    eta_controller: np.ndarray
    medium: RadioMedium
    p_max_mw: float
    episodes: np.ndarray | None = None
    seed: int = 0


@dataclass
class Allocation:
    """Transmit powers (mW) and the transmitting set; ``isolated`` removes interference.
    ``only`` names the one subnetwork that may transmit (round robin): the engine then
    works on that subnetwork alone, which must agree with ``active``. ``subbands`` holds each
    subnetwork's sub-band bit mask (bit k: sub-band k; K > 1 only; ``None``: every sub-band,
    the whole band as one shared channel), over which ``power_mw`` is split evenly."""

    power_mw: np.ndarray
    active: np.ndarray
    isolated: bool = False
    only: int | None = None
    subbands: np.ndarray | None = None


class Scheme(ABC):
    """Base of all schemes. Subclasses set ``kind`` and declare their parameters in
    ``PARAMS`` as ``name: (type, default, check, explanation)``; a scheme with tunable
    parameters names their typed policy in ``POLICY`` (:mod:`cosim.policy`)."""

    kind: ClassVar[str]
    PARAMS: ClassVar[Mapping[str, tuple[type, Any, Any, str]]] = {}
    POLICY: ClassVar[type[Policy] | None] = None
    subslots: int = 1

    def __init__(self, name: str, params: Mapping[str, Any]) -> None:
        self.name = name
        self.params = dict(params)

    @classmethod
    def validate_params(cls, params: Mapping[str, Any], prefix: str) -> dict[str, Any]:
        """Check ``params`` against ``PARAMS`` with the scenario's typed loader
        (:func:`cosim.schema.coerce`: the same types and messages as every scenario key);
        fill defaults; raise :class:`~cosim.schema.FieldError` on unknown keys."""
        for k in params:
            check(k in cls.PARAMS, f"{prefix}.{k}", f"unknown parameter for {cls.kind} "
                  f"(known: {', '.join(sorted(cls.PARAMS)) or 'none'})")
        out: dict[str, Any] = {}
        for k, (tp, default, ok, why) in cls.PARAMS.items():
            v = coerce(params.get(k, default), tp, f"{prefix}.{k}")
            check(ok is None or ok(v), f"{prefix}.{k}", why)
            out[k] = v
        return out

    def start_batch(self, medium: RadioMedium) -> None:  # noqa: B027 - optional hook
        """Called once per episode batch before the first TTI."""

    def channel_changed(self, medium: RadioMedium) -> None:  # noqa: B027 - optional hook
        """Called when block fading has redrawn the gains (``channel.fading_coherence_ms``)."""

    @abstractmethod
    def allocate(self, view: SlotView) -> Allocation:
        """Powers and transmitting set of one (sub-)slot."""

    def stats(self) -> dict[str, Any]:
        """Scheme-specific counters for the run summary (e.g. solver fallbacks)."""
        return {}
