"""The online loop's simulator in a child process (manipulation/sim_process.py): the same
observations, contexts and trials as in this process, errors that reach the caller, and a
child that never outlives its parent (nor do the workers of manipulation/pools.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from manipulation.errors import BitesimError, ConfigError
from manipulation.sim_process import LocalSimulator, SimulationProcess, rss_mb

ROOT = Path(__file__).resolve().parents[1]


def _without_clocks(record) -> dict:
    """A TrialRecord as a dict without its wall clocks (the plan's timings included)."""
    d = {k: v for k, v in asdict(record).items() if not k.startswith("wall")}
    d["plan"] = {k: v for k, v in d["plan"].items() if k not in ("timing_s", "ik_solve_time_s",
                                                                 "plan_time_s")}  # fmt: skip
    return d


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie has exited
        return stat.read().split(") ")[1][0] != "Z"


def _descendants(pid: int) -> list[int]:
    with open(f"/proc/{pid}/task/{pid}/children") as f:
        kids = [int(p) for p in f.read().split()]
    return kids + [d for k in kids for d in _descendants(k)]


@pytest.fixture(scope="module")
def child():
    """A child replaced after every trial, its first station kind prepared (and prepared
    again in every new child)."""
    with SimulationProcess(trials_per_child=1) as sim:
        assert sim.prepare([("wall", "banana", 5)]) == 1
        yield sim


@pytest.mark.parametrize(("scene", "food", "action", "seed"), [
    ("wall", "banana", "TA-0", 5),
    ("isolated", "carrot", "VS-90", 1),
])  # fmt: skip
def test_the_child_observes_and_simulates_as_this_process_does(child, scene, food, action, seed):
    local = LocalSimulator()
    started = child.children_started
    rgb, depth = child.observe(scene, food, seed)
    rgb_here, depth_here = local.observe(scene, food, seed)
    assert np.array_equal(rgb, rgb_here) and np.array_equal(depth, depth_here, equal_nan=True)
    assert _without_clocks(child.trial(scene, food, action, seed)) == _without_clocks(
        local.trial(scene, food, action, seed)
    )
    assert child.kept_stations() >= 1 and child.pid != os.getpid()
    assert 50 < child.rss_mb() < 4000 and np.isfinite(rss_mb())
    pid, spare = child.pid, child.spare_pid  # the replacement, getting ready beside it
    assert spare is not None and spare != pid
    child.observe(scene, food, seed)  # a trial was run: the fresh child serves this
    assert child.children_started == started + 1 and child.pid == spare
    assert child.kept_stations() >= 1  # the prepared kind, built again


def test_contexts_come_from_the_child_as_from_this_process(child):
    """The context function travels to the child once and to every replacement."""
    from learning.contexts import PixelContext

    local = LocalSimulator()
    with pytest.raises(BitesimError, match="use_context first"):
        local.observe_context("wall", "banana", 5)
    local.use_context(PixelContext())
    child.use_context(PixelContext())
    for scene, food, seed in [("wall", "banana", 5), ("isolated", "carrot", 1)]:
        seen = child.observe_context(scene, food, seed)
        here = local.observe_context(scene, food, seed)
        assert np.array_equal(seen.rgb, here.rgb) and np.array_equal(seen.context, here.context)
        assert seen.context.shape == (PixelContext().dim,) and seen.render_s > 0
        pid = child.pid
        child.trial(scene, food, "VS-0", seed)
    child.observe_context("wall", "banana", 5)  # a replacement child has it too
    assert child.pid != pid


def test_trials_per_child_must_be_positive():
    with pytest.raises(BitesimError, match="trials_per_child: got 0; valid: >= 1 or None"):
        SimulationProcess(trials_per_child=0)
    with pytest.raises(BitesimError, match="spare_lead_trials: got -1; valid: >= 0"):
        SimulationProcess(trials_per_child=2, spare_lead_trials=-1)


def test_what_a_child_counts_is_trials_or_observations():
    with pytest.raises(BitesimError, match="counts: got 'steps'; valid: trials, observations"):
        SimulationProcess(counts="steps")


def test_a_local_observation_as_a_future_carries_its_error():
    future = LocalSimulator().submit_observe_context("isolated", "apple", 0)
    assert future.done()
    with pytest.raises(BitesimError, match="no context function"):
        future.result()


def test_the_spare_child_starts_its_lead_before_the_swap_or_at_it():
    """With a lead of 1 of 2 trials the spare starts after the first trial; with 0, a
    replacement is started at the swap. Either serves the same observation."""
    local = LocalSimulator().observe("isolated", "apple", 0)
    for lead in (1, 0):
        with SimulationProcess(trials_per_child=2, spare_lead_trials=lead) as sim:
            first = sim.pid
            assert sim.spare_pid is None
            sim.trial("isolated", "apple", "VS-0", 0)
            assert (sim.spare_pid is not None) == (lead == 1)
            sim.trial("isolated", "apple", "VS-0", 0)
            spare = sim.spare_pid
            rgb, depth = sim.observe("isolated", "apple", 0)
            assert sim.pid not in (first, None) and sim.children_started == 2
            assert spare is None or sim.pid == spare
            assert np.array_equal(rgb, local[0]) and np.array_equal(depth, local[1], equal_nan=True)


def test_a_child_that_only_simulates_is_replaced_before_its_next_trial():
    """Beside an observer, the simulating child never observes: it is replaced when a trial
    finds it due, and the trial is the same there."""
    local = _without_clocks(LocalSimulator().trial("isolated", "apple", "VS-0", 0))
    with SimulationProcess(trials_per_child=1, spare_lead_trials=0) as sim:
        sim.trial("isolated", "apple", "VS-0", 0)
        assert sim.children_started == 1
        record = sim.trial("isolated", "apple", "VS-0", 0)
        assert sim.children_started == 2
    assert _without_clocks(record) == local


def test_a_project_error_in_the_child_reaches_the_caller_as_itself(child):
    with pytest.raises(ConfigError, match="food: got 'bananas'; valid: one of: apple"):
        child.observe("wall", "bananas", 0)
    with pytest.raises(ConfigError, match="action"):
        child.trial("wall", "banana", "XX-0", 0)
    with pytest.raises(ConfigError, match="scene: got 'walls'"):
        child.prepare([("walls", "banana", 5)])
    assert child.kept_stations() >= 0  # and the child still serves
    for _ in range(2):  # the spare made before the error, then one made after it
        child.trial("wall", "banana", "VS-0", 5)
        child.observe("wall", "banana", 5)  # replacements prepare only what was accepted


def test_a_dead_child_is_one_clear_error_and_outside_its_block_too():
    with SimulationProcess() as sim:
        os.kill(sim.pid, signal.SIGKILL)
        with pytest.raises(BitesimError, match="simulation process died.*--resume"):
            sim.observe("isolated", "apple", 0)
    with pytest.raises(BitesimError, match="not running"):
        sim.kept_stations()


@pytest.mark.parametrize(("module", "start"), [
    ("manipulation.sim_process", "SimulationProcess() as sim:\n        pids = [sim.pid]"),
    # A child and the spare that gets ready beside it.
    ("manipulation.sim_process",
     "SimulationProcess(trials_per_child=1) as sim:\n        pids = [sim.pid, sim.spare_pid]"),
    # The dataset's and the sweeps' pool, its two workers started at once by its env.
    ("manipulation.pools",
     "WorkerPool(2, env={'BITESIM_T': '1'}) as pool:\n        pids = pool.pids"),
], ids=["simulation process", "with its spare", "worker pool"])  # fmt: skip
def test_children_end_when_their_parent_is_killed_outright(tmp_path, module, start):
    script = tmp_path / "parent.py"
    script.write_text(
        "import sys, time\n"
        f"from {module} import *\n"
        "if __name__ == '__main__':\n"
        f"    with {start}\n"
        "        print(*pids, flush=True)\n"
        "        time.sleep(120)\n"
    )
    parent = subprocess.Popen([sys.executable, str(script)], cwd=str(ROOT),
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        pids = [int(p) for p in parent.stdout.readline().split()]
        assert pids and all(_alive(pid) for pid in pids)
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=30)
        deadline = time.monotonic() + 15
        while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(_alive(pid) for pid in pids), "a child outlived its killed parent"
    finally:
        parent.kill()
        parent.stdout.close()


def test_ctrl_c_stops_the_episode_cleanly_and_its_child_too(tmp_path):
    """Ctrl-C reaches the CLI and its child at once: one line, no traceback, the finished
    step checkpointed, the child gone. The episode has 10 steps so that the Ctrl-C sent as
    step 1 is printed lands inside it: with speculative trials the later steps take ~0.5 s
    each, and a 3-step episode could end before a loaded machine delivered it."""
    pexpect = pytest.importorskip("pexpect")
    from learning import online

    out = tmp_path / "ep"
    args = ["-m", "learning.cli", "online", "--out", str(out), "--context", "pixels",
            "--pretrain", "none", "--foods", "banana", "--scenes", "isolated", "--items", "1",
            "--attempts", "10"]  # fmt: skip
    env = {**os.environ, "DRAKE_ALLOW_NETWORK": "meshcat"}
    cli = pexpect.spawn(sys.executable, args, cwd=str(ROOT), env=env, encoding="utf-8",
                        timeout=180)  # fmt: skip
    cli.expect(r"\[  1/10\]")
    children = _descendants(cli.pid)  # the forkserver, its simulating child, the tracker
    assert len(children) >= 2
    cli.sendintr()
    assert cli.expect([pexpect.EOF, pexpect.TIMEOUT], timeout=60) == 0, cli.before
    cli.close()
    assert cli.exitstatus == 130, cli.before
    assert "bitesim online: interrupted" in cli.before and "Traceback" not in cli.before
    meta, _ = online.read_checkpoint(out / online.CHECKPOINT_FILE)
    assert meta["t"] >= 1
    deadline = time.monotonic() + 15
    while any(_alive(p) for p in children) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(_alive(p) for p in children)


@pytest.mark.parametrize("argv, lead", [([], None), (["--spare-lead", "0"], 0),
                                        (["--spare-lead", "3"], 3)])  # fmt: skip
def test_bitesim_online_passes_its_spare_lead_to_the_simulation_process(
    argv, lead, tmp_path, monkeypatch, capsys
):
    """``--spare-lead N`` reaches SimulationProcess (0: the replacement starts at the swap,
    no second child beside the working one); without it the process's own default holds,
    which the option's help names."""
    import manipulation.sim_process as sim_process
    from learning.cli import main

    seen = {}

    def fake(**kwargs):
        seen.update(kwargs)
        raise BitesimError("stopped by the test")

    monkeypatch.setattr(sim_process, "SimulationProcess", fake)
    base = ["online", "--out", str(tmp_path / "on"), "--items", "1", "--attempts", "1",
            "--context", "pixels", "--pretrain", "none", "--foods", "banana",
            "--scenes", "isolated"]  # fmt: skip
    assert main(base + argv) == 2
    assert "stopped by the test" in capsys.readouterr().err
    assert seen.get("spare_lead_trials") == lead
    assert ("spare_lead_trials" in seen) == (lead is not None)
    with pytest.raises(SystemExit) as done:
        main(["online", "--help"])
    assert done.value.code == 0
    help_text = " ".join(capsys.readouterr().out.split())
    assert f"(default {sim_process.SPARE_LEAD_TRIALS}, manipulation.sim_process" in help_text
