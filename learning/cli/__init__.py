"""The ``bitesim`` command line: one entry point, one module per subcommand.

Each subcommand module's docstring gives its help: the summary line reads
``"``bitesim NAME``: one-line help."`` and the next paragraph is the description
``bitesim NAME --help`` prints. The module exposes ``add_arguments(parser)``, which adds its
options and sets ``func`` (called with the parsed namespace, returning an exit code). The
CLI holds no logic: it parses, calls importable functions and prints. Heavy imports
(pydrake, torch) happen inside the subcommand functions so ``bitesim --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from learning.bandits.errors import PolicyConfigError
from manipulation.errors import BitesimError

# Subcommand modules under learning.cli, in the order --help lists them.
SUBCOMMANDS = [
    "demo",
    "foods",
    "smoke",
    "trial",
    "sweep",
    "dataset",
    "report",
    "online",
    "features",
    "experiment",
    "paper",
    "plan",
]


class UsageError(Exception):
    """A command line argparse cannot parse (an unknown option, a bad value, a missing
    argument); ``main`` reports it as one line, like every user error."""


class CommandParser(argparse.ArgumentParser):
    """argparse's parser, raising :class:`UsageError` where argparse would print its usage and
    exit (subcommand parsers are made of the same class)."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: error: {message}")


def command_help(name: str, docstring: str) -> tuple[str, str]:
    """(help, description) of subcommand ``name`` from its module's docstring."""
    summary, _, rest = docstring.strip().partition("\n\n")
    prefix = f"``bitesim {name}``: "
    if not summary.startswith(prefix):
        raise ValueError(f"learning.cli.{name}: docstring must start with {prefix!r}")
    help_text = " ".join(summary[len(prefix) :].split()).rstrip(".")
    description = " ".join(rest.partition("\n\n")[0].split())
    return help_text, description or help_text


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered."""
    parser = CommandParser(
        prog="bitesim",
        description="Simulated robot-assisted bite acquisition with human-in-the-loop bandits.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"learning.cli.{name}")
        help_text, description = command_help(name, module.__doc__ or "")
        module.add_arguments(sub.add_parser(name, help=help_text, description=description))
    return parser


def check_output_paths(args: argparse.Namespace) -> None:
    """Refuse, before any work, an output path that cannot be written: each subcommand
    declares its output directories and files (``set_defaults(output_dirs=...,
    output_files=...)``), and the same two rules (manipulation/user_input.py) check them."""
    from manipulation.user_input import output_dir, output_file

    for dests, check in (("output_dirs", output_dir), ("output_files", output_file)):
        for dest in getattr(args, dests, ()):
            value = getattr(args, dest, None)
            if value is not None and value is not True and value is not False:
                check(value, "--" + dest.replace("_", "-"))


def main(argv: list[str] | None = None) -> int:
    """Run ``bitesim``; user errors (a command line that does not parse included) print one
    line to stderr and return 2."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as err:
        print(err, file=sys.stderr)
        return 2
    try:
        check_output_paths(args)
        return int(args.func(args) or 0)
    except (BitesimError, PolicyConfigError) as err:
        print(f"bitesim {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bitesim {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Whoever read the output stopped (`bitesim trial ... | head -2`): end quietly, as
        # Unix tools do, with stdout on /dev/null so the exit's flush cannot fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
