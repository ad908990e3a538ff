"""Flag parsing shared by the sub-commands."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from contextlib import contextmanager

from cosim.commands import UsageError
from cosim.deployment import PlacementError
from cosim.scenario import Scenario, ScenarioError, load_scenario


@contextmanager
def placement_errors_as_scenario_errors(scenario: Scenario) -> Iterator[None]:
    """A density that cannot be placed is the scenario's fault: say so, with its key."""
    try:
        yield
    except PlacementError as exc:
        raise ScenarioError(scenario.source, "deployment.subnetworks", str(exc)) from None


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario YAML file (e.g. scenarios/n30.yaml)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set traffic.period_ms=4 (repeatable)")
    p.add_argument("--schemes", help="comma-separated scheme names (default: all of the scenario)")
    p.add_argument("--seed", type=int, help="seed (default: the scenario's)")


def _int_at_least(text: str, low: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if v < low:
        raise argparse.ArgumentTypeError(f"must be >= {low}, not {v}")
    return v


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: a whole number >= 0."""
    return _int_at_least(text, 0)


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    return load_scenario(args.scenario, overrides=args.overrides)


def selected_schemes(scenario: Scenario, names: str | None) -> list[str]:
    if not names:
        return [s.name for s in scenario.schemes]
    picked = [n.strip() for n in names.split(",") if n.strip()]
    if not picked:
        raise UsageError("--schemes: give at least one scheme name")
    for n in picked:
        try:
            scenario.scheme(n)
        except ScenarioError as exc:
            raise UsageError(f"--schemes: {exc.message}") from None
    return picked


def check_seed(seed: int | None) -> None:
    if seed is not None and seed < 0:
        raise UsageError(f"--seed: must be >= 0, not {seed}")
