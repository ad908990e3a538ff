"""Power-control schemes, registered by kind, and their typed policies.

Add a scheme: subclass :class:`~cosim.schemes.base.Scheme` in its own module and list it
here; if it has tunable parameters, give it a :class:`~cosim.policy.Policy`
(listed in :data:`~cosim.policy.POLICIES`) and name it in ``POLICY``."""

from __future__ import annotations

from cosim.policy import POLICIES, Param, Policy, policy_type
from cosim.schemes.base import Allocation, Scheme, SlotView
from cosim.schemes.cica import Cica, CicaPolicy, cica_power
from cosim.schemes.fixed import FixedPower
from cosim.schemes.mpr import MaxProdRate
from cosim.schemes.no_interference import NoInterference
from cosim.schemes.round_robin import RoundRobin
from cosim.schemes.subband import SubbandScheme

SCHEME_KINDS: dict[str, type[Scheme]] = {
    cls.kind: cls for cls in (NoInterference, FixedPower, RoundRobin, Cica, MaxProdRate,
                              SubbandScheme)
}


def make_scheme(name: str, kind: str, params) -> Scheme:
    """Instantiate the scheme of ``kind`` with validated ``params``."""
    return SCHEME_KINDS[kind](name, params)


__all__ = ["POLICIES", "SCHEME_KINDS", "Allocation", "CicaPolicy", "Param", "Policy", "Scheme",
           "SlotView", "cica_power", "make_scheme", "policy_type"]
