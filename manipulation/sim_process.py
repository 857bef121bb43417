"""Drake's side of a closed loop, in this process or in a child process of its own.

A loop that alternates learning and simulation (``bitesim online``) asks two things of the
simulator each step: the observation of a piece (:func:`manipulation.execute.
render_observation`) with its context (the loop's context function, installed once with
``use_context``: a picklable callable ``(rgb, depth, scene) -> vector``), and the trial of
an action on it (:func:`manipulation.execute.run_trial` on the camera station that rendered
it). Both run on kept (warm) stations.

- :class:`LocalSimulator` runs them in this process.
- :class:`SimulationProcess` runs them in a child process that owns the stations and the
  context function (for the network: torch and its weights, loaded from their file),
  replaced by a fresh one every ``trials_per_child`` trials, so Drake's, VTK's and torch's
  native memory stays bounded however long the loop runs, and never shares a heap with the
  learner's (the policy). Results are the same bit for bit: the child runs the same functions
  on the same seeds (docs/benchmarks.md, "The online loop's memory: Drake in a child
  process of its own", measures both sides).

Both are context managers with the same methods; a child that dies ends the loop with a
:class:`~manipulation.errors.BitesimError` naming it (what the loop checkpointed is kept),
and a project error raised in the child reaches the caller as itself.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

import numpy as np

from manipulation import warm
from manipulation.allocator import trial_process_env
from manipulation.errors import BitesimError
from manipulation.execute import render_observation, run_trial
from manipulation.pools import environment, exit_with_parent
from manipulation.station import CameraConfig
from manipulation.trial_setup import prepare_stations


def rss_mb(pid: int | str = "self") -> float:
    """A process's resident set size in MB (Linux /proc; NaN where it is not readable)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


def _start_child(parent_pid: int) -> None:
    """The child's initializer: it ends once ``parent_pid`` is gone
    (:func:`~manipulation.pools.exit_with_parent`), and it ignores Ctrl-C, which the
    terminal sends to the whole process group: the parent handles it (its checkpoint is
    kept) and stops the child."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent_pid)


COUNTS = ("trials", "observations")  # what SimulationProcess's trials_per_child counts
SPARE_LEAD_TRIALS = 5  # ~15 s at the online loop's ~3 s a step: a replacement takes ~10 s

ContextFunction = Callable[[np.ndarray, np.ndarray, str], np.ndarray]


@dataclass
class Observation:
    """A rendered observation's RGB image and context, and how long each took (s)."""

    rgb: np.ndarray
    context: np.ndarray
    render_s: float
    context_s: float


def observe_with(context: ContextFunction | None, scene: str, food: str, seed: int) -> Observation:
    """Render the trial's pre-grasp observation and apply ``context`` to it."""
    if context is None:
        raise BitesimError("no context function in the simulator (use_context first)")
    tic = time.perf_counter()
    rgb, depth = render_observation(scene, food, seed)
    toc = time.perf_counter()
    x = np.asarray(context(rgb, depth, scene))
    return Observation(rgb, x, toc - tic, time.perf_counter() - toc)


def prepare_with(
    context: ContextFunction | None, trials: list[tuple[str, str, int]], render: bool = True
) -> int:
    """Build (and render once on) the kept stations the (scene, food, seed) trials need
    (:func:`manipulation.trial_setup.prepare_stations`), then pass the first trial's
    observation through ``context`` once, so that its first allocations (torch's, for a
    network) are taken here too, not in the loop; the loop's steps are the same bit for
    bit. ``render=False``: the stations are not rendered on (a process that only runs
    trials). Returns how many stations were built."""
    built = prepare_stations(list(trials), render=render)
    if context is not None and trials:
        observe_with(context, *trials[0])
    return built


_CHILD_CONTEXT: ContextFunction | None = None  # the child's, from SimulationProcess.use_context


def _loaded(context: ContextFunction) -> ContextFunction:
    """``context``, its ``load()`` called if it has one (a network's weights, from their
    file: a bad file fails here, before the first step)."""
    load = getattr(context, "load", None)
    if callable(load):
        load()
    return context


def _install_context(context: ContextFunction) -> None:
    """In the child: keep ``context``, loaded now."""
    global _CHILD_CONTEXT
    _CHILD_CONTEXT = _loaded(context)


def _prepare_in_child(trials: list[tuple[str, str, int]], render: bool = True) -> int:
    return prepare_with(_CHILD_CONTEXT, trials, render)


def _observe_in_child(scene: str, food: str, seed: int) -> Observation:
    return observe_with(_CHILD_CONTEXT, scene, food, seed)


def result_of(future: Future):
    """A child's answer; a child that died is one clear :class:`BitesimError`."""
    try:
        return future.result()
    except BrokenProcessPool as err:
        raise BitesimError(
            f"the simulation process died ({err}); the steps checkpointed so far are kept, "
            "continue with --resume"
        ) from None


@dataclass
class _Spare:
    """The replacement child getting ready: its executor, its pid's future and the futures
    of the work sent to it (the context function, the prepared stations)."""

    executor: ProcessPoolExecutor
    pid: Future
    pending: list[Future]

    def send(self, fn, *args) -> None:
        self.pending.append(self.executor.submit(fn, *args))


def _done_future(fn, *args) -> Future:
    """``fn(*args)`` called now, as a done Future (``result()`` raises what it raised, as a
    child's would)."""
    future: Future = Future()
    try:
        future.set_result(fn(*args))
    except Exception as err:
        future.set_exception(err)
    return future


class LocalSimulator:
    """The simulator in this process (tests, debugging, a replay that needs the stations)."""

    _context: ContextFunction | None = None

    def __enter__(self) -> LocalSimulator:
        return self

    def __exit__(self, *exc) -> None:
        pass

    def prepare(self, trials: list[tuple[str, str, int]], render: bool = True) -> int:
        """Build (and, with ``render``, render once on) the kept stations the (scene, food,
        seed) trials need, and warm the context function on the first (:func:`prepare_with`);
        returns how many stations were built."""
        return prepare_with(self._context, list(trials), render)

    def observe(self, scene: str, food: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """The trial's pre-grasp (rgb, depth) observation."""
        return render_observation(scene, food, seed)

    def use_context(self, context: ContextFunction) -> None:
        """The context function :meth:`observe_context` applies (loaded now, if it loads)."""
        self._context = _loaded(context)

    def observe_context(self, scene: str, food: str, seed: int) -> Observation:
        """The trial's pre-grasp observation with its context (:meth:`use_context` first)."""
        return observe_with(self._context, scene, food, seed)

    def submit_observe_context(self, scene: str, food: str, seed: int) -> Future:
        """:meth:`observe_context` as a Future (here: done when it returns)."""
        return _done_future(self.observe_context, scene, food, seed)

    def trial(self, scene: str, food: str, action: str, seed: int):
        """Plan and simulate ``action`` on the trial's piece, on the camera station that
        rendered its observation (one piece loaded per step); its TrialRecord."""
        return run_trial(scene, food, action, seed, camera=CameraConfig())

    def submit_trial(self, scene: str, food: str, action: str, seed: int) -> Future:
        """:meth:`trial` as a Future (here: done when it returns)."""
        return _done_future(self.trial, scene, food, action, seed)

    def kept_stations(self) -> int:
        return warm.num_kept()

    def rss_mb(self) -> float:
        """Resident memory of the process that simulates (this one), MB."""
        return rss_mb()


class SimulationProcess(LocalSimulator):
    """The simulator in one child process (started with ``start_method``, one BLAS thread);
    use as a context manager: the child starts on entry and stops on exit, or within a
    second of this process's death however it dies.

    ``trials_per_child``: after that many trials the child is replaced by a fresh one before
    the next observation, which builds (and renders once on) the stations of the last
    :meth:`prepare` again (None: one child for the whole loop). Drake's and VTK's memory
    then stays bounded however long the loop runs; results are the same bit for bit,
    since a fresh station gives the same observation and trial as a kept one.

    ``spare_lead_trials``: the replacement is started that many trials before it is due and
    gets ready (imports, the context function, the prepared stations: ~10 s) beside the
    child that is still working, on the core the waiting loop leaves idle; at the swap the
    loop waits only for what is left of it. 0 starts it at the swap.

    ``counts``: what ``trials_per_child`` and ``spare_lead_trials`` count, ``"trials"`` or
    ``"observations"`` (a process that only observes, ahead of a loop's steps: observations
    submitted before a replacement finish in the child that took them).
    """

    def __init__(
        self,
        start_method: str = "forkserver",
        trials_per_child: int | None = None,
        spare_lead_trials: int = SPARE_LEAD_TRIALS,
        counts: str = "trials",
    ):
        if counts not in COUNTS:
            raise BitesimError(f"counts: got {counts!r}; valid: {', '.join(COUNTS)}")
        if trials_per_child is not None and trials_per_child < 1:
            raise BitesimError(f"trials_per_child: got {trials_per_child}; valid: >= 1 or None")
        if spare_lead_trials < 0:
            raise BitesimError(f"spare_lead_trials: got {spare_lead_trials}; valid: >= 0")
        self.start_method = start_method if sys.platform != "win32" else "spawn"
        self.trials_per_child = trials_per_child
        self.spare_lead_trials = spare_lead_trials
        self.counts = counts
        self.children_started = 0
        self._executor: ProcessPoolExecutor | None = None
        self._pid: int | None = None
        self._spare: _Spare | None = None
        self._done = 0
        self._prepared: list[tuple[str, str, int]] = []
        self._prepared_render = True
        self._context = None

    def __enter__(self) -> SimulationProcess:
        self._start()
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None and self._executor is not None:
            # Leaving on an error or Ctrl-C: the child's current work is not needed, and
            # waiting for it would hold up the exit.
            with contextlib.suppress(ProcessLookupError):
                os.kill(self._pid, signal.SIGTERM)
        self._stop_spare()
        self._stop()

    def _launch(self) -> tuple[ProcessPoolExecutor, Future]:
        """A new child process, started now (its pid's future)."""
        # The child inherits these as it starts: one OpenMP thread, jemalloc where the
        # machine has it (manipulation/allocator.py).
        with environment({"OMP_NUM_THREADS": "1", **trial_process_env()}):
            executor = ProcessPoolExecutor(
                1,
                mp_context=mp.get_context(self.start_method),
                initializer=_start_child,
                initargs=(os.getpid(),),
            )
            return executor, executor.submit(os.getpid)  # started in submit, env still set

    def _start(self) -> None:
        self._executor, pid = self._launch()
        self._pid = result_of(pid)
        self._started()

    def _started(self) -> None:
        self.children_started += 1
        self._done = 0
        self._start_spare_if_due()

    def _stop(self, cancel: bool = True) -> None:
        """End the child; ``cancel``: drop the work it has not started (else it finishes it,
        and its futures keep their results)."""
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=cancel)
            self._executor = None

    def _count(self, unit: str) -> None:
        """One more ``unit`` of work ("trials" or "observations") sent to the child."""
        if unit == self.counts:
            self._done += 1
            self._start_spare_if_due()

    def _start_spare_if_due(self) -> None:
        """Start the replacement child once the current one is ``spare_lead_trials`` trials
        from its last, and send it the context function and the prepared stations (it works
        on them while this process waits for the current child)."""
        if self.trials_per_child is None or self.spare_lead_trials == 0:
            return
        if self._spare is not None:
            return
        if self._done >= self.trials_per_child - self.spare_lead_trials:
            self._launch_spare()

    def _launch_spare(self) -> None:
        """Start the replacement child and send it the context function and the prepared
        stations, without waiting for them."""
        executor, pid = self._launch()
        self._spare = _Spare(executor, pid, [])
        if self._context is not None:
            self._spare.send(_install_context, self._context)
        if self._prepared:
            self._spare.send(_prepare_in_child, self._prepared, self._prepared_render)

    @property
    def spare_pid(self) -> int | None:
        """The replacement child's process id while it gets ready (None when there is none)."""
        return None if self._spare is None else result_of(self._spare.pid)

    def _stop_spare(self) -> None:
        """End the spare without waiting for its work (leaving, nothing it builds is needed)."""
        if self._spare is None:
            return
        with contextlib.suppress(BitesimError, ProcessLookupError):  # already gone: fine
            os.kill(self.spare_pid, signal.SIGTERM)
        self._spare.executor.shutdown(wait=True, cancel_futures=True)
        self._spare = None

    def _renew_if_due(self) -> None:
        """Replace the child once it has done ``trials_per_child`` of what it counts: by the
        spare (once it is ready), or by a child started now. Called before each observation
        and each trial, so a trial runs in the child that rendered its observation."""
        if self.trials_per_child is None or self._done < self.trials_per_child:
            return
        self._stop(cancel=False)
        if self._spare is None:  # no lead: started at the swap
            self._launch_spare()
        spare, self._spare = self._spare, None
        self._executor = spare.executor
        self._pid = result_of(spare.pid)
        for future in spare.pending:
            result_of(future)
        self._started()

    @property
    def pid(self) -> int | None:
        """The child's process id (None before entry)."""
        return self._pid

    def _submit(self, fn, *args, **kwargs) -> Future:
        if self._executor is None:
            raise BitesimError("the simulation process is not running (use it in a with block)")
        try:
            return self._executor.submit(fn, *args, **kwargs)
        except BrokenProcessPool:
            future: Future = Future()
            future.set_exception(BrokenProcessPool("the child is gone"))
            return future

    def _call(self, fn, *args, **kwargs):
        return result_of(self._submit(fn, *args, **kwargs))

    def prepare(self, trials: list[tuple[str, str, int]], render: bool = True) -> int:
        trials = list(trials)
        built = self._call(_prepare_in_child, trials, render)
        # Only what the working child accepted: replacements redo it.
        self._prepared, self._prepared_render = trials, render
        if self._spare is not None:
            self._spare.send(_prepare_in_child, trials, render)
        return built

    def observe(self, scene: str, food: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
        self._renew_if_due()
        return self._call(render_observation, scene, food, seed)

    def use_context(self, context: ContextFunction) -> None:
        """Send ``context`` to the child (pickled: a network goes as its file's path and
        loads there, now); a replacement child gets it again."""
        self._call(_install_context, context)
        self._context = context
        if self._spare is not None:
            self._spare.send(_install_context, context)

    def observe_context(self, scene: str, food: str, seed: int) -> Observation:
        return result_of(self.submit_observe_context(scene, food, seed))

    def submit_observe_context(self, scene: str, food: str, seed: int) -> Future:
        """Start the observation and its context in the child, without waiting: its Future
        (``result()`` raises what :meth:`observe_context` would)."""
        self._renew_if_due()
        future = self._submit(_observe_in_child, scene, food, seed)
        self._count("observations")
        return future

    def trial(self, scene: str, food: str, action: str, seed: int):
        return result_of(self.submit_trial(scene, food, action, seed))

    def submit_trial(self, scene: str, food: str, action: str, seed: int) -> Future:
        """Start the trial in the child, without waiting: its Future (``result()`` raises
        what :meth:`trial` would)."""
        self._renew_if_due()  # a child that only simulates (an observer beside it) renews here
        future = self._submit(run_trial, scene, food, action, seed, camera=CameraConfig())
        self._count("trials")
        return future

    def kept_stations(self) -> int:
        return self._call(warm.num_kept)

    def rss_mb(self) -> float:
        """Resident memory of the child, MB."""
        return self._call(rss_mb)
