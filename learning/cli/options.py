"""Options several subcommands share, each declared once, and the argparse types that check
numbers while parsing: a bad value stops ``bitesim`` before any work, with one line that
names the option, the value and what is valid."""

from __future__ import annotations

import argparse
from pathlib import Path


def integer(low: int):
    """An argparse ``type``: an integer >= ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low:
            raise argparse.ArgumentTypeError(f"got {text!r}; valid: an integer >= {low}")
        return value

    parse.__name__, parse.low = "integer", low  # the CLI fuzz corpus reads both
    return parse


SEED = integer(0)
COUNT = integer(1)


def add_seed(p, what: str = "master seed", default: int | None = 0) -> None:
    """``--seed``: a non-negative integer."""
    shown = f" (default {default})" if default is not None else " (default 0)"
    p.add_argument("--seed", type=SEED, default=default, help=what + shown)


def add_workers(p, default: int | None = None, what: str = "parallel worker processes") -> None:
    """``--workers``: a positive integer; the default ``None`` means every core."""
    shown = f"default {default}" if default is not None else "default: all cores"
    p.add_argument("--workers", type=COUNT, default=default, help=f"{what} ({shown})")


def add_path(p, flag: str, default, what: str, metavar: str = "DIR", shown=None) -> None:
    """A path option. Its default (if any) is shown in the help, or ``shown`` where the
    default is ``None`` but the command then uses that path (so it knows none was named)."""
    shown = default if shown is None else shown
    note = f" (default {shown})" if shown is not None else ""
    value = Path(default) if default is not None else None
    p.add_argument(flag, type=Path, default=value, metavar=metavar, help=what + note)


def add_names(p, flag: str, what: str) -> None:
    """A list of names (foods, scenes, actions), default ``None``: all of them."""
    p.add_argument(flag, nargs="+", default=None, help=f"{what} (default: all)")


def add_flag(p, flag: str, what: str) -> None:
    """A store-true switch."""
    p.add_argument(flag, action="store_true", help=what)


def add_quick(p) -> None:
    """``--quick``: the small grid of smoke runs."""
    add_flag(p, "--quick", "a small grid for smoke runs")


def add_trial(p, food: str | None = None, action: str | None = None) -> None:
    """``--food``, ``--action``, ``--scene``, ``--seed`` and ``--primitive``: one trial.
    Without a default, the food and the action are required."""
    for flag, default, what in (
        ("--food", food, "food name (see `bitesim foods`)"),
        ("--action", action, "primitive name, e.g. VS-0 or TA-90"),
    ):
        shown = f" (default {default})" if default is not None else ""
        p.add_argument(flag, default=default, required=default is None, help=what + shown)
    p.add_argument("--scene", default="isolated", help="scene name or file (default isolated)")
    add_seed(p, "trial seed")
    p.add_argument("--primitive", default=None, metavar="FILE",
                   help="a primitives YAML file (default: the six canonical ones)")  # fmt: skip


def add_skewer(p) -> None:
    """``--skewer FILE``: a skewer-model settings file (manipulation/skewer_file.py)."""
    p.add_argument(
        "--skewer",
        default=None,
        metavar="FILE",
        help="a skewer settings YAML file: SkewerConfig fields to change, e.g. the edge "
        "split's or the entry point's reading (default: the shipped model)",
    )


def skewer_config(args):
    """The SkewerConfig ``--skewer`` names (None: the shipped model)."""
    if getattr(args, "skewer", None) is None:
        return None
    from manipulation.skewer_file import load_skewer_config

    return load_skewer_config(args.skewer)


def add_value(p, flag: str, metavar: str, what: str) -> None:
    """An optional string value (an address, an output file or folder), default ``None``."""
    p.add_argument(flag, default=None, metavar=metavar, help=what)


def add_count(p, flag: str, default: int, what: str, metavar: str = "N") -> None:
    """A positive integer with a default, shown in the help."""
    p.add_argument(flag, type=COUNT, default=default, metavar=metavar,
                   help=f"{what} (default {default})")  # fmt: skip


def add_number(p, flag: str, what: str) -> None:
    """An optional real number, default ``None`` (the command's or the config's own)."""
    p.add_argument(flag, type=float, default=None, help=what)
