"""Names shared by the Rerun recording ([`cosim.recording`][cosim.recording]) and its blueprint
([`viz.blueprint`][viz.blueprint]): the timeline and the entity paths. Neither imports the other."""

from __future__ import annotations

TIMELINE = "sim_time"
"""The name of the simulation-time timeline (a duration; one trace step is 1 ms)."""


def entity_path(scheme: str, episode: int, *parts: str | int) -> str:
    """``/<scheme>/ep<episode>/<parts...>``; an integer part is a subnetwork index ``%02d``."""
    tail = [f"{p:02d}" if isinstance(p, int) else p for p in parts]
    return "/" + "/".join([scheme, f"ep{episode}", *tail])
