"""Power-control schemes, found by kind through [`cosim.registry`][cosim.registry], and their
policies.

cosim's own schemes, sub-band allocators and power policies register here under their
scenario names; a plugin's are found the same way (an entry point or an import path,
[`cosim.registry`][cosim.registry]). A scheme subclasses [`Scheme`][cosim.schemes.base.Scheme]; one
with tunable parameters names its [`Policy`][cosim.policy.Policy] in ``POLICY``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from cosim import registry
from cosim.errors import AllocationError, SchemeFailure
from cosim.policy import POLICIES, Param, Policy, policy_type, set_plugin_lookup
from cosim.schemes.base import (
    Allocation,
    Allocator,
    PowerPolicy,
    Scheme,
    SlotView,
    check_allocation,
)
from cosim.schemes.cica import Cica, CicaPolicy, cica_power
from cosim.schemes.fixed import FixedPower
from cosim.schemes.mpr import MaxProdRate
from cosim.schemes.no_interference import NoInterference
from cosim.schemes.round_robin import RoundRobin
from cosim.schemes.subband import ALLOCATORS, POWERS, SubbandScheme

for _cls in (NoInterference, FixedPower, RoundRobin, Cica, MaxProdRate, SubbandScheme):
    registry.register("scheme", _cls.kind, _cls)
for _name in ALLOCATORS:  # run by SubbandScheme itself
    registry.register("allocator", _name, _name)
for _name in POWERS:
    registry.register("power", _name, _name)

def _plugin_class(role: str, name: str) -> Any:
    """A plugin's class for [`cosim.policy.plugin_policy`][cosim.policy.plugin_policy] (None: a
    built-in or none)."""
    if name in registry.BUILTINS[role]:
        return None
    try:
        return registry.resolve(role, name).target
    except registry.PluginError:
        return None


set_plugin_lookup(_plugin_class)

SCHEME_KINDS: dict[str, type[Scheme]] = registry.BUILTINS["scheme"]
"""The built-in scheme kinds, the registry's own table (a plugin is not listed here:
[`scheme_class`][cosim.schemes.scheme_class])."""


def scheme_class(kind: str) -> type[Scheme]:
    """The scheme class of ``kind``: a built-in, an entry point or an import path
    ([`PluginError`][cosim.registry.PluginError] if none)."""
    return registry.resolve("scheme", kind).target


def make_scheme(name: str, kind: str, params: Mapping[str, Any]) -> Scheme:
    """Instantiate the scheme of ``kind`` with validated ``params``."""
    return scheme_class(kind)(name, params)


__all__ = ["POLICIES", "SCHEME_KINDS", "Allocation", "AllocationError", "Allocator",
           "CicaPolicy", "Param", "Policy", "PowerPolicy", "Scheme", "SchemeFailure", "SlotView",
           "check_allocation", "cica_power", "make_scheme", "policy_type", "scheme_class"]
