"""The ``cosim`` command: one sub-command per module in [`cosim.commands`][cosim.commands].

Every sub-command runs through one boundary
([`cosim.errors.call_guarded`][cosim.errors.call_guarded]): errors in what the user gave (scenario
file, flags, paths) end with one line on stderr and exit code 2, faults of the machine (disk full,
read-only place, port in use) with one line and exit code 74, anything else with one line and 70;
nothing half-written is left behind and no traceback is shown unless ``cosim --debug``. Ctrl-C
(SIGINT) and SIGTERM/SIGHUP stop cosim and its worker processes promptly, with one line saying what
was kept (exit 130, 143, 129).
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
from collections.abc import Sequence
from typing import NoReturn

from cosim import stopping
from cosim.commands import COMMANDS
from cosim.errors import EXIT_CODES_HELP, call_guarded, debug_wanted, kept_of

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")
_LINK = re.compile(r"\[`([^`\]]+)`\]\[[\w.]*\]")


def plain_text(doc: str | None) -> str | None:
    """A docstring as plain text for ``--help``: ``[`x`][cosim.x]`` -> x, ``:mod:`x``` -> x,
    ````x```` -> x."""
    if doc is None:
        return None
    return _ROLE.sub(r"\1", _LINK.sub(r"\1", doc)).replace("``", "")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cosim`` and all its sub-commands (help texts as plain text)."""
    parser = _Parser(prog="cosim", description=plain_text(__doc__.splitlines()[0]),
                     epilog=EXIT_CODES_HELP)
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback of an error (also: COSIM_DEBUG=1)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, module in COMMANDS.items():
        module.add_parser(sub, name)
    for p in sub.choices.values():
        p.description = plain_text(p.description)
        p.formatter_class = argparse.RawDescriptionHelpFormatter
        p.epilog = EXIT_CODES_HELP
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show the full traceback of an error (also: COSIM_DEBUG=1)")
    return parser


def _interrupted(exc: KeyboardInterrupt) -> int:
    """One line for a stop (Ctrl-C, SIGTERM, SIGHUP): what stopped cosim and what was kept."""
    stopping.delivered()
    signum = getattr(exc, "signum", signal.SIGINT)  # a KeyboardInterrupt before ours
    kept = kept_of(exc) or "nothing half-written was left behind"
    print(f"cosim: stopped by {signal.Signals(signum).name}; {kept}", file=sys.stderr)
    return 128 + signum


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``cosim`` with ``argv`` (default: the command line); returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    if not argv:
        parser.print_help(sys.stderr)
        return 2
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2, already printed)
        return int(exc.code or 0)

    def command() -> int | None:
        stopping.install()  # inside the boundary: a stop from the first handler on is one line
        return args.func(args)

    return call_guarded(command, debug=debug_wanted(args.debug), on_interrupt=_interrupted)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
