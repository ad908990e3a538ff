"""Where cosim finds the code a scenario names: schemes, sub-band allocators, power policies,
plants ([`cosim.plant_plugin`][cosim.plant_plugin]).

A ``kind`` (``schemes.x.kind``), an ``allocator`` or a ``power`` of a ``subband`` scheme is
resolved in one of three ways, the same for built-ins and plugins:

1. a **built-in** name (``cica``, ``sisa``, ...), registered by cosim itself with
   [`register`][cosim.registry.register];
2. the name of an **entry point** of an installed distribution, in the group of its role
   ([`GROUPS`][cosim.registry.GROUPS]: ``cosim.schemes``, ``cosim.allocators``, ``cosim.powers``,
   ``cosim.plants``),
   as pytest and Gymnasium find their plugins (``importlib.metadata``)::

       [project.entry-points."cosim.schemes"]
       mine = "mylab.power:MyPolicy"

3. an **import path** ``package.module:Class`` written in the scenario.

The class found must subclass the role's base
([`cosim.schemes.base.Scheme`][cosim.schemes.base.Scheme],
[`cosim.schemes.base.Allocator`][cosim.schemes.base.Allocator],
[`cosim.schemes.base.PowerPolicy`][cosim.schemes.base.PowerPolicy]). Anything wrong (no such name, a
module that does not import, a missing attribute, a class of the wrong base, an entry point that
fails to load, a ``MEDIA`` that is not a tuple of
[`MEDIA_KINDS`][cosim.registry.MEDIA_KINDS]) is one [`PluginError`][cosim.registry.PluginError]
naming the route and the cause; the scenario loader turns it into ``file: schemes.x.kind:
...`` (exit code 2).

Which radio media a scheme, allocator or power runs on is declared by its class's ``MEDIA``
([`cosim.schemes.base.Parameterised`][cosim.schemes.base.Parameterised]; dense only unless
it says more); [`media`][cosim.registry.media] reads it for a name.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from cosim.errors import UsageError

GROUPS = {"scheme": "cosim.schemes", "allocator": "cosim.allocators", "power": "cosim.powers",
          "plant": "cosim.plants"}
"""Role -> the entry-point group its plugins are listed in."""

MEDIA_KINDS = ("dense", "sparse")
"""The radio media a class may declare in its ``MEDIA`` (``radio.interference.medium``:
``dense``, the whole gain matrix [E, M, N(, K)]; ``sparse``, the neighbour lists of
[`cosim.sparse_medium.SparseMedium`][cosim.sparse_medium.SparseMedium])."""

BUILTIN_MEDIA: dict[str, dict[str, tuple[str, ...]]] = {role: {} for role in GROUPS}
"""Role -> name -> the media of a built-in that is a name, not a class (the sub-band
allocators and powers: [`declare_media`][cosim.registry.declare_media])."""

_WORD = {"scheme": "scheme kind", "allocator": "allocator", "power": "power policy",
         "plant": "plant dynamics"}
BUILTINS: dict[str, dict[str, Any]] = {role: {} for role in GROUPS}
"""Role -> name -> what a built-in name stands for (filled by
[`register`][cosim.registry.register])."""
_FOUND: dict[tuple[str, str], Any] = {}  # resolved plugins (a process imports each once)


class PluginError(UsageError):
    """A kind, allocator or power that cannot be resolved: ``message`` says why in one line.

    Parameters
    ----------
    message : str
        The route tried and the cause (no such name, a module that does not import, a
        class of the wrong base, ...).

    Examples
    --------
    >>> import cosim.schemes  # registers the built-ins
    >>> from cosim import PluginError
    >>> from cosim.registry import resolve
    >>> resolve("scheme", "cica").route
    'built-in'
    >>> try:
    ...     resolve("scheme", "os.path:join")
    ... except PluginError as exc:
    ...     print(exc.message)
    'os.path:join' is not a cosim.schemes.base.Scheme subclass (it is function)
    """


@dataclass(frozen=True)
class Found:
    """What a name resolved to: the ``target`` (a class, or for a built-in allocator or
    power its name), and the ``route`` it came by (``built-in``, ``entry point <dist>`` or
    ``import path``)."""

    target: Any
    route: str


BASES: dict[str, type] = {}
"""Role -> the class its plugins subclass (registered by
[`cosim.schemes.base`][cosim.schemes.base])."""


def register_base(role: str, base: type) -> None:
    """Make ``base`` the class a plugin of ``role`` must subclass."""
    BASES[role] = base


def register(role: str, name: str, target: Any) -> None:
    """Make ``name`` a built-in of ``role`` (cosim's own schemes, allocators and powers)."""
    BUILTINS[role][name] = target


def declare_media(role: str, name: str, media: tuple[str, ...]) -> None:
    """Declare the media of the built-in ``name`` of ``role`` that is run by name (a class
    declares its own in ``MEDIA``)."""
    BUILTIN_MEDIA[role][name] = tuple(media)


def media(role: str, name: str) -> tuple[str, ...]:
    """The radio media (of [`MEDIA_KINDS`][cosim.registry.MEDIA_KINDS]) the scheme kind,
    allocator or power ``name`` runs on: its class's ``MEDIA`` (checked), or what a built-in
    run by name declared ([`declare_media`][cosim.registry.declare_media]; dense only if
    nothing). [`PluginError`][cosim.registry.PluginError] if ``name`` does not resolve.

    Examples
    --------
    >>> import cosim.schemes  # registers the built-ins
    >>> from cosim.registry import media
    >>> media("scheme", "cica"), media("allocator", "sisa")
    (('dense', 'sparse'), ('dense', 'sparse'))
    """
    target = resolve(role, name).target
    if isinstance(target, type):
        return check_media(name, target)
    return BUILTIN_MEDIA[role].get(name, ("dense",))


def check_media(name: str, cls: type) -> tuple[str, ...]:
    """``cls.MEDIA`` (``("dense",)`` when it declares none) if it is a non-empty tuple of
    [`MEDIA_KINDS`][cosim.registry.MEDIA_KINDS], else a
    [`PluginError`][cosim.registry.PluginError] naming ``name``."""
    declared = getattr(cls, "MEDIA", ("dense",))
    if not (isinstance(declared, tuple) and declared
            and all(isinstance(m, str) and m in MEDIA_KINDS for m in declared)):
        raise PluginError(f"{name!r} declares MEDIA = {declared!r}: it must be a tuple of the "
                          f"media it runs on, of {MEDIA_KINDS} (e.g. ('dense', 'sparse'))")
    return declared


def builtins(role: str) -> dict[str, Any]:
    """The built-in names of ``role`` and what they stand for (registered by
    [`cosim.schemes`][cosim.schemes] when it is imported: every route to a scheme imports it)."""
    return dict(BUILTINS[role])


def installed(role: str) -> dict[str, metadata.EntryPoint]:
    """The entry points of ``role``'s group in the installed distributions, by name."""
    return {ep.name: ep for ep in metadata.entry_points(group=GROUPS[role])}


def known(role: str) -> str:
    """The names a scenario may use for ``role``, for messages."""
    plugins = sorted(installed(role))
    text = ", ".join(sorted(builtins(role)))
    if plugins:
        text += f"; installed plugins: {', '.join(plugins)}"
    return text + "; or an import path package.module:Class"


def resolve(role: str, name: str) -> Found:
    """The built-in, entry point or import path ``name`` of ``role``;
    [`PluginError`][cosim.registry.PluginError] if there is none or it is not usable."""
    if not isinstance(name, str) or not name:
        raise PluginError(f"must be a name or an import path package.module:Class, not {name!r}")
    table = builtins(role)
    if not table:  # the registry is a table below the schemes: they fill it on import
        raise PluginError("cosim's built-ins are not registered yet: import cosim.schemes "
                          "(cosim.schemes.scheme_class resolves a kind)")
    if name in table:
        return Found(table[name], "built-in")
    key = (role, name)
    if key not in _FOUND:
        _FOUND[key] = _load(role, name)
    return _FOUND[key]


def _load(role: str, name: str) -> Found:
    if ":" in name:
        target, route = _import(name), "import path"
    else:
        ep = installed(role).get(name)
        if ep is None:
            raise PluginError(f"unknown {_WORD[role]} {name!r} (known: {known(role)})")
        dist = f"{ep.dist.name} {ep.dist.version}" if ep.dist is not None else "?"
        try:
            target = ep.load()
        except Exception as exc:  # noqa: BLE001 - whatever the plugin raises: one line
            raise PluginError(f"the entry point {name!r} of {dist} (group {GROUPS[role]}, "
                              f"{ep.value}) does not load: {type(exc).__name__}: "
                              f"{_first_line(exc)}") from None
        route = f"entry point of {dist}"
    _check_base(role, name, target)
    return Found(target, route)


def _import(path: str) -> Any:
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute or ":" in attribute:
        raise PluginError(f"{path!r} is not an import path package.module:Class")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise PluginError(f"cannot import {module_name!r} for {path!r}: no module named "
                          f"{exc.name!r} (is the plugin installed in this environment?)"
                          ) from None
    except Exception as exc:  # noqa: BLE001 - an error inside the plugin's module
        raise PluginError(f"importing {module_name!r} for {path!r} failed: "
                          f"{type(exc).__name__}: {_first_line(exc)}") from None
    target: Any = module
    for part in attribute.split("."):
        if not hasattr(target, part):
            raise PluginError(f"module {module_name!r} has no attribute {attribute!r}")
        target = getattr(target, part)
    return target


def _check_base(role: str, name: str, target: Any) -> None:
    base = BASES[role]
    if not (isinstance(target, type) and issubclass(target, base)):
        what = type(target).__name__ if not isinstance(target, type) else target.__name__
        raise PluginError(f"{name!r} is not a {base.__module__}.{base.__name__} subclass "
                          f"(it is {what})")
    if role != "plant":
        check_media(name, target)


def _first_line(exc: BaseException) -> str:
    return (str(exc).strip().splitlines() or [""])[0]

