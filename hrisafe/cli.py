"""The ``hrisafe`` command line: argparse subcommands, thin.

Each subcommand lives in ``hrisafe.commands.<name>``. Bad input (a flag argparse rejects or any
``HrisafeError``) ends with one line on stderr, ``hrisafe <command>: error: <message>``, and exit
code 2; nothing else is printed.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import os
import sys
from typing import NoReturn

from hrisafe import __version__
from hrisafe.errors import HrisafeError

# command name -> (module, one-line help). Order is the order of `hrisafe --help`.
COMMANDS: dict[str, tuple[str, str]] = {
    "scenarios": ("hrisafe.commands.scenarios", "list the built-in scenarios"),
    "simulate": ("hrisafe.commands.simulate", "simulate a scenario in Drake and write its logs"),
    "optimize": ("hrisafe.commands.optimize", "design admittance gains under a force limit"),
    "iso": ("hrisafe.commands.iso", "ISO/TS 15066 Annex A limits per body region"),
    "sweep": ("hrisafe.commands.sweep", "run a scenario over a grid of config values"),
    "verify": ("hrisafe.commands.verify", "Monte Carlo verification of a design"),
    "reproduce": ("hrisafe.commands.reproduce", "re-run the thesis's experiments in simulation"),
    "report": ("hrisafe.commands.report", "build a PDF report"),
    "export": (
        "hrisafe.commands.export",
        "write a design's gains for a ros2 admittance controller",
    ),
    "demo": ("hrisafe.commands.demo", "the main job on the default scenario, with a report"),
}


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (argparse prints the usage block first)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {_one_line(message)}\n")


def _one_line(message: str) -> str:
    return " ".join(str(message).split())


@dataclasses.dataclass
class _Cli:
    parser: argparse.ArgumentParser  # the top-level parser
    module: object | None  # the chosen command's module
    command_parser: argparse.ArgumentParser | None  # its sub-parser


def _build_parser(argv: list[str]) -> _Cli:
    parser = _Parser(
        prog="hrisafe",
        description="Safe physical human-robot interaction for the Kinova Gen3 7-DoF arm.",
    )
    parser.add_argument("--version", action="version", version=f"hrisafe {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = next((a for a in argv if not a.startswith("-")), None)
    cli = _Cli(parser, None, None)
    for name, (mod_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == chosen:
            cli.module = importlib.import_module(mod_name)
            cli.module.add_arguments(p)
            cli.command_parser = p
    return cli


def program() -> NoReturn:
    """The ``hrisafe`` program (and ``python -m hrisafe``): :func:`main` on ``sys.argv``, then
    the process ends with its status. After a command whose module sets ``EXIT_AT_ONCE = True``
    (it leaves no process, thread or open file behind) and that ran to its end, the process
    ends without the interpreter's teardown of its modules (a few tenths of a second with Drake
    loaded): standard output and error are flushed first."""
    status, module = _run_command(sys.argv[1:])
    if getattr(module, "EXIT_AT_ONCE", False):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)


def main(argv: list[str] | None = None) -> int:
    """Run the command ``argv`` (default ``sys.argv[1:]``) in this process; its exit status."""
    return _run_command(sys.argv[1:] if argv is None else list(argv))[0]


def _run_command(argv: list[str]) -> tuple[int, object | None]:
    """The exit status, and the command's module when the command ran to its end (else None)."""
    cli = _build_parser(argv)
    try:
        args, extra = cli.parser.parse_known_args(argv)
        if extra:  # reported by the command's parser, under its name
            (cli.command_parser or cli.parser).error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as stop:  # --help, --version, or a usage error already printed
        return int(stop.code or 0), None
    if cli.module is None:
        cli.parser.print_help()
        return (0 if not argv else 2), None
    from hrisafe.processes import sigterm_interrupts

    try:
        with sigterm_interrupts():  # SIGTERM ends the command as Ctrl-C does, cleaned up
            return int(cli.module.run(args) or 0), cli.module
    except HrisafeError as err:
        print(f"hrisafe {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return 2, None
    except OSError as err:  # the system refused a file (disk full, permissions): one line
        where = f" {err.filename!r}" if err.filename else ""
        print(
            f"hrisafe {args.command}: error: cannot write or read{where}: "
            f"{err.strerror or _one_line(err)}; outputs are written atomically, so nothing "
            "half-written was left",
            file=sys.stderr,
        )
        return 2, None
    except KeyboardInterrupt as stop:
        terminated = _terminated(stop)
        print(
            f"hrisafe {args.command}: {'terminated (SIGTERM)' if terminated else 'interrupted'}",
            file=sys.stderr,
        )
        return (143 if terminated else 130), None


def _terminated(stop: BaseException) -> bool:
    """Whether the interrupt ``stop`` is (or was raised while handling) a SIGTERM."""
    from hrisafe.processes import Terminated

    seen = set()
    while stop is not None and id(stop) not in seen:
        if isinstance(stop, Terminated):
            return True
        seen.add(id(stop))
        stop = stop.__cause__ or stop.__context__
    return False


if __name__ == "__main__":
    program()
