"""jemalloc in the trial processes: chosen by BITESIM_ALLOCATOR, exact either way."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from learning.cli import main
from manipulation import allocator
from manipulation.allocator import jemalloc_library, trial_process_env
from manipulation.errors import ConfigError

FAKE = "/opt/fake/libjemalloc.so.2"


@pytest.fixture
def fake_library(monkeypatch):
    monkeypatch.setattr(allocator, "jemalloc_library", lambda: FAKE)
    monkeypatch.delenv("BITESIM_ALLOCATOR", raising=False)
    monkeypatch.delenv("LD_PRELOAD", raising=False)


def test_jemalloc_is_preloaded_ahead_of_what_is_there(fake_library, monkeypatch):
    assert trial_process_env() == {"LD_PRELOAD": FAKE}
    monkeypatch.setenv("LD_PRELOAD", "/lib/other.so")
    assert trial_process_env() == {"LD_PRELOAD": f"{FAKE} /lib/other.so"}
    monkeypatch.setenv("LD_PRELOAD", f"/lib/other.so:{FAKE}")
    assert trial_process_env() == {}  # already there


@pytest.mark.parametrize("choice", ["system", "SYSTEM", " system "])
def test_the_system_allocator_can_be_chosen(fake_library, monkeypatch, choice):
    monkeypatch.setenv("BITESIM_ALLOCATOR", choice)
    assert trial_process_env() == {}


def test_no_library_means_the_system_allocator(monkeypatch):
    monkeypatch.setattr(allocator, "jemalloc_library", lambda: None)
    monkeypatch.delenv("BITESIM_ALLOCATOR", raising=False)
    assert trial_process_env() == {}


def test_an_unknown_allocator_is_refused_naming_the_valid_ones(fake_library, monkeypatch):
    monkeypatch.setenv("BITESIM_ALLOCATOR", "tcmalloc")
    with pytest.raises(ConfigError, match="BITESIM_ALLOCATOR: got 'tcmalloc'.*jemalloc, system"):
        trial_process_env()


def test_the_cli_stops_on_an_unknown_allocator_with_one_line(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("BITESIM_ALLOCATOR", "tcmalloc")
    argv = ["sweep", "--foods", "apple", "--scenes", "isolated", "--action", "VS-0",
            "--seeds", "1", "--workers", "2", "--out", str(tmp_path / "sweep")]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "BITESIM_ALLOCATOR: got 'tcmalloc'" in err and "jemalloc, system" in err


POOL_AND_HERE = """
import json
from manipulation.allocator import allocator_of
from manipulation.dataset.store import strip_wall_clock
from manipulation.parallel import TrialSpec, run_trials, trial_pool_map

specs = [TrialSpec("isolated", "grape", "TV-0", 3), TrialSpec("wall", "banana", "TA-90", 1)]
pooled = [strip_wall_clock(r) for r in run_trials(specs, workers=2, progress=False)]
workers = sorted(set(trial_pool_map(allocator_of, [None, None], 2)))
here = [strip_wall_clock(r) for r in run_trials(specs, workers=1, progress=False)]
print(json.dumps({"parent": allocator_of(), "workers": workers, "same": pooled == here}))
"""


@pytest.mark.skipif(jemalloc_library() is None, reason="jemalloc is not installed here")
def test_pool_trials_run_on_jemalloc_and_equal_the_same_trials_run_in_the_parent():
    # A fresh process, as the CLI is: its first pool starts the forkserver (a pytest worker
    # may have started one already, without jemalloc, for another test).
    env = {k: v for k, v in os.environ.items() if k not in ("BITESIM_ALLOCATOR", "LD_PRELOAD")}
    run = subprocess.run([sys.executable, "-c", POOL_AND_HERE], env=env, capture_output=True,
                         text=True, timeout=300, check=True)  # fmt: skip
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out == {"parent": "system", "workers": ["jemalloc"], "same": True}
