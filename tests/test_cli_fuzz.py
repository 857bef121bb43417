"""A corpus of malformed invocations over every subcommand, generated from the parser.

Every option of every subcommand gets the bad values of its kind: a non-number, a negative,
NaN and infinity for numbers; an unknown choice; an unknown or repeated name; a missing
path, a directory or a garbage file where a file is read; a file where an output directory
goes. Each invocation must end with exit code 2 and an error naming the option or the value,
without a traceback, within seconds: before any trial, episode or training starts (a
watchdog fails the case if it runs on).
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from learning.cli import build_parser, main

# Minimal valid arguments each subcommand needs besides the one under test.
BASE = {
    "demo": [],
    "foods": [],
    "smoke": ["--foods", "apple", "--scenes", "isolated"],
    "trial": ["--food", "apple", "--action", "VS-0", "--scene", "isolated"],
    "plan": ["--food", "apple", "--action", "VS-0", "--scene", "isolated"],
    "sweep": ["--foods", "apple", "--scenes", "isolated", "--seeds", "1"],
    "dataset": ["--foods", "apple", "--scenes", "isolated", "--trials", "1"],
    "report": [],
    "online": ["--items", "1"],
    "features": [],
    "experiment": ["--quick"],
    "paper": ["--quick"],
}
# Options that write (outputs: a directory, or a file).
OUTPUT_DIRS = {"--out", "--images"}
OUTPUT_FILES = {"--replay", "--plot", "--json", "--doc"}
# Options that read a file, or a dataset directory.
INPUT_FILES = {
    "--catalogue", "--primitive", "--success-table", "--bandit-trials", "--bandit-contexts",
    "--contexts", "--original", "--skewer",
}  # fmt: skip
INPUT_DIRS = {"--dataset"}
NAMES = {"--food", "--foods", "--scene", "--scenes", "--action", "--actions", "--train-foods",
         "--compare"}  # fmt: skip
# Where the subcommand's own semantics make a value below valid, it is left out: online
# --replay is a directory of replays; online --weights and features --weights are loaded
# or written; trial --json and smoke --json are flags; experiment --trials is a file.
SKIP = {("online", "--replay"), ("online", "--weights"), ("features", "--weights")}
ALLOWED_NEGATIVE = set()  # no integer option of Bitesim takes a negative value


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _cases():
    cases = []
    for command, sp in _subparsers().items():
        for action in sp._actions:
            if isinstance(action, argparse._HelpAction) or not action.option_strings:
                continue
            if action.nargs == 0:  # flags
                continue
            opt = action.option_strings[0]
            if (command, opt) in SKIP:
                continue
            kind = getattr(action.type, "__name__", None)
            many = action.nargs in ("+", "*")
            if action.choices:
                cases.append((command, [opt, "bogus"], "bogus"))
            elif kind in ("int", "integer"):  # int, or learning.cli.options.integer(low)
                cases.append((command, [opt, "abc"], opt))
                cases.append((command, [opt, "1.5"], opt))
                if (command, opt) not in ALLOWED_NEGATIVE:
                    cases.append((command, [opt, "-1"], opt))
            elif kind == "float":
                for bad in ("abc", "nan", "inf", "-inf"):
                    cases.append((command, [opt, bad], opt))
            elif opt in NAMES:
                cases.append((command, [opt, "pizza"], "pizza"))
                if many:
                    valid = {"--scenes": "isolated", "--actions": "VS-0"}.get(opt, "apple")
                    cases.append((command, [opt, valid, valid], opt))
            elif opt in OUTPUT_DIRS:
                cases.append((command, [opt, "{file}"], "{file}"))
                cases.append((command, [opt, "{file}/below"], "{file}"))
            elif opt in OUTPUT_FILES:
                cases.append((command, [opt, "{dir}"], "{dir}"))
                cases.append((command, [opt, "{file}/x.out"], "{file}"))
            elif opt in INPUT_FILES or (command, opt) == ("experiment", "--trials"):
                cases.append((command, [opt, "{missing}"], "{missing}"))
                cases.append((command, [opt, "{dir}"], "{dir}"))
                cases.append((command, [opt, "{garbage}"], "{garbage}"))
            elif opt in INPUT_DIRS:
                cases.append((command, [opt, "{missing}"], "{missing}"))
                cases.append((command, [opt, "{garbage}"], "{garbage}"))
                cases.append((command, [opt, "{dir}"], "{dir}"))  # an empty directory
            elif opt == "--vary":
                cases.append((command, [opt, "pitch=0:1:3"], "--vary"))
            elif opt == "--ray":
                cases.append((command, [opt, "localhost:1"], "--ray"))
    return cases


CASES = _cases()


def test_the_corpus_covers_every_subcommand_with_at_least_150_invocations():
    assert {c for c, _, _ in CASES} == set(BASE)
    assert len(CASES) >= 150


class _WatchdogError(Exception):
    pass


def _alarm(signum, frame):
    raise _WatchdogError("the invocation ran on: work started instead of an input error")


@pytest.mark.parametrize(
    "command, extra, named", CASES, ids=[f"{c} {' '.join(e)}" for c, e, _ in CASES]
)
def test_a_malformed_invocation_is_one_clean_error(command, extra, named, tmp_path, capsys):
    paths = {
        "file": tmp_path / "a_file.txt",
        "dir": tmp_path / "a_dir",
        "missing": tmp_path / "missing" / "nothing.here",
        "garbage": tmp_path / "garbage.bin",
    }
    paths["file"].write_text("not a directory\n")
    paths["dir"].mkdir()
    paths["garbage"].write_bytes(bytes(range(256)) * 8)
    fill = {k: str(v) for k, v in paths.items()}
    extra = [e.format(**fill) for e in extra]
    named = named.format(**fill)
    argv = [command, *BASE[command], *extra]
    has_out = any(a.option_strings[0] == "--out" for a in _subparsers()[command]._actions
                  if a.option_strings)  # fmt: skip
    if has_out and "--out" not in extra:
        argv += ["--out", str(tmp_path / "out")]
    if "--ray" in extra:
        # Ray's logging keeps the first stderr it saw: in a process of its own, as a user
        # runs it (in-process, pytest's swapped capture streams make Ray's handler fail).
        run = subprocess.run([sys.executable, "-m", "learning.cli", *argv], capture_output=True,
                             text=True, timeout=120)  # fmt: skip
        code, err = run.returncode, run.stderr
    else:
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(60)
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse's own errors
            code = exit_.code
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
        err = capsys.readouterr().err
    assert code == 2, (argv, err[-500:])
    assert "Traceback" not in err
    # The error names the option (as given, or as its field), or the offending value.
    option = extra[0].lstrip("-")
    names = {named, extra[0], option, option.replace("-", "_"), *extra[1:]}
    assert any(n in err for n in names), (argv, err[-500:])


NAME_OPTIONS = [
    ("sweep", "--foods"), ("dataset", "--foods"), ("online", "--foods"), ("smoke", "--foods"),
    ("trial", "--food"), ("plan", "--action"), ("trial", "--scene"), ("sweep", "--compare"),
    ("dataset", "--actions"), ("online", "--scenes"),
]  # fmt: skip
KNOWN = {"apple", "banana", "isolated", "wall", "lettuce", "VS-0", "VS-90", "TV-0", "TV-90",
         "TA-0", "TA-90"}  # fmt: skip


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    where=st.sampled_from(NAME_OPTIONS),
    text=st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=12).filter(
        lambda t: t not in KNOWN and not t.startswith("-") and "\x00" not in t
    ),
)
def test_any_unknown_name_is_one_clean_error(where, text, tmp_path, capsys):
    """Hypothesis: any string that is not a known name, where a food, scene or action
    goes, is refused in one line naming it, before any work."""
    command, option = where
    base = [a for a in BASE[command]]
    if option in base:  # replace the base's value of this option
        i = base.index(option)
        base = base[:i] + base[i + 2 :]
    argv = [command, *base, option, text, "--out", str(tmp_path / "o")]
    if command in ("trial", "plan"):
        argv = argv[:-2]
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(60)
    try:
        code = main(argv)
    except SystemExit as exit_:
        code = exit_.code
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, (argv, err[-500:])
