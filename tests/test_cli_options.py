"""The CLI's shared pieces: help from each subcommand's docstring, the integer option types."""

from __future__ import annotations

import argparse
import importlib

import pytest

from learning.cli import SUBCOMMANDS, build_parser, command_help, main, options


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_help_and_description_come_from_the_module_docstring(name):
    doc = importlib.import_module(f"learning.cli.{name}").__doc__
    help_text, description = command_help(name, doc)
    assert help_text and description
    assert " ".join(doc.split()).startswith(f"``bitesim {name}``: {help_text}")
    assert _subparsers()[name].description == description


def test_a_docstring_without_the_summary_form_is_refused():
    with pytest.raises(ValueError, match="``bitesim demo``: "):
        command_help("demo", "The main job.")


def _integer_options():
    for command, parser in _subparsers().items():
        for action in parser._actions:
            low = getattr(action.type, "low", None)
            if low is not None:
                yield command, action.option_strings[0], action.type, low


INTEGER_OPTIONS = list(_integer_options())


def test_seeds_and_counts_are_typed():
    typed = {(c, o) for c, o, _, _ in INTEGER_OPTIONS}
    assert {
        ("demo", "--seed"),
        ("trial", "--seed"),
        ("paper", "--workers"),
        ("experiment", "--seeds"),
        ("experiment", "--policy-seeds"),
    } <= typed
    assert len(typed) >= 15


@pytest.mark.parametrize("command, option, parse, low", INTEGER_OPTIONS)
def test_integer_option_takes_its_bound_and_refuses_below_it(command, option, parse, low):
    assert parse(str(low)) == low
    assert parse(str(low + 7)) == low + 7
    for bad in (str(low - 1), "1.5", "", "seven"):
        with pytest.raises(argparse.ArgumentTypeError, match=f">= {low}"):
            parse(bad)


def test_a_bad_count_stops_the_cli_with_one_line_naming_option_and_value(capsys):
    assert main(["paper", "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert err == "bitesim paper: error: argument --workers: got '0'; valid: an integer >= 1\n"


@pytest.mark.parametrize(
    "argv", [[], ["nonsense"], ["trial", "--bogus"], ["plan"], ["trial", "--seed", "x"]]
)
def test_every_usage_error_is_one_line_and_code_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ": error: " in err and "usage" not in err, err


def test_integer_bounds():
    assert options.SEED("0") == 0 and options.COUNT("1") == 1
    assert options.integer(-3)("-3") == -3


def test_a_reader_that_stops_early_ends_the_command_quietly():
    """`bitesim foods | head -1`: the pipe closes before the command has written; it ends
    with the shell's broken-pipe status and no traceback."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "learning.cli", "foods"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # long before the command prints
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err
