"""The closed loop: a bandit learns online from simulated acquisitions (``bitesim online``).

An episode presents ``items`` food items one after another; each gets ``attempts``
consecutive steps. At every step:

1. **render** - the item's food is placed in the item's scene from the step's trial seed and
   the wrist camera's pre-grasp RGB-D view is rendered
   (:func:`manipulation.execute.render_observation`: the observation ``run_observed_trial``
   would store, before any contact, the same whichever action follows);
2. **features** - a :class:`learning.contexts.ContextFn` turns it into a context, where the
   observation was rendered (the simulator's ``observe_context``: for ``bitesim online``, in
   its simulation process, which loads the network from its file), scaled as the offline
   replay scales its dataset (below);
3. **decide** - the policy (LinUCB, Exp-Decay or LinUCB-QG; ``StepInfo.query_cost`` is the
   workload model's c_CL(t)) picks a robot action or the query action;
4. on a query the **expert** answers (the oracle's best action for the food, or the person
   at the terminal; a person may answer "skip": the robot then takes its own argmax-UCB
   action);
5. **plan + simulate** - the executed action (the policy's or the expert's) is planned and
   simulated in Drake (:func:`manipulation.execute.run_trial`, same seed, on the station that
   rendered the observation; steps 1 and 5 run in the episode's ``simulator``, which for
   ``bitesim online`` is a child process of its own: :mod:`manipulation.sim_process`); the physics'
   success label is the reward, the policy updates the executed action's arm with it, and
   the workload state advances (a query raises it, a skipped one too: the person was asked);
6. **checkpoint** - the step's context is appended to ``contexts.f64``, then the policy's
   Generator state, the workload, the step counter and the log so far are written
   atomically (one ``.npz``, tmp + ``os.replace``; :mod:`learning.online_checkpoint`).

With ``speculate`` (``bitesim online --speculate``), while step t's trial runs, the second
simulator renders step t + 1 and starts the trial of the action step t + 1 is likely to
execute; step t + 1 takes that record if it executes that action, else runs its own.

Decisions (method.md leaves them open; they follow :mod:`learning.environment`):

* An item is a (food, scene) pair; the foods come in a seeded random order (a new
  permutation each time the list is used up), each item's scene is drawn uniformly from
  ``scenes``. Every attempt is a *fresh piece* of the item's food (its own trial seed, so its
  own size, pose and perception error), like the replay's ``fresh_observation=True``.
* Trial seeds: ``sha256("bitesim-online/{seed}/{t}")`` (63 bits); the item plan from
  ``learning.seeds.generator(seed, "online_plan")``; the policy's Generator from
  ``generator(seed, "policy", 0)`` (policy seed 0 of ``learning.experiment``).
* Contexts are divided by one global scale, the median row norm of the pretraining
  dataset's contexts (the replay's ``scaling="global"``); without a dataset each context is
  scaled to unit norm. The policy appends the bias.
* The policy is pretrained on the dataset's foods whose best pitch is in the ``pretrain``
  setting (default TA or TV, D_p), exactly as the offline experiment.
* Metrics: the per-step task reward is the observed label (the simulator's s(x, a) is not
  known in closed form), so ``r_task`` is the episode's success rate; when a success table
  is available, ``r_task_table`` is the mean table rate of the executed actions and
  ``r_kappa`` is computed from its best actions (window 10) under the default reading's
  kappa rule. r_CL is reported at all three scales; ``M_wt`` and ``M_wc`` use the default
  reading's (:data:`learning.readings.DEFAULT_READING`, the per-item total). All of them
  come from ``EpisodeRecord.summary`` and :mod:`learning.metrics`.
* LinUCB-QG's decision is logged with its reason: the query gap and the threshold
  w * c_CL(t) it was compared with (``gap``, ``threshold``; NaN for the other methods).

Resuming (``resume=True``) reads the checkpoint, checks that the configuration and the
resources (context function, pretraining data, success table) are the same, rebuilds the
pretrained policy and replays the logged updates, restores its Generator, the workload and
the log, and continues with the next step: the final log, metrics and policy state equal
those of an uninterrupted run, bit for bit.
"""

from __future__ import annotations

import copy
import json
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict
from pathlib import Path

import numpy as np

from learning import metrics
from learning.bandits import (
    QUERY,
    StepInfo,
)
from learning.contexts import ContextFn
from learning.environment import divide_by_scale
from learning.experts import Expert, Query, SuccessTable
from learning.online_checkpoint import (
    CHECKPOINT_FILE,
    CHECKPOINT_VERSION,
    atomic_savez,
    read_checkpoint,
    write_context,
)
from learning.online_config import (
    DEFAULT_ALPHA,
    DEFAULT_C,
    DEFAULT_PARAMS,
    DEFAULT_W,
    EXPERTS,
    OnlineConfig,
    PlannedStep,
    plan_online,
    policy_config,
    step_seed,
    workload_model,
)
from learning.online_policy import Pretraining, build_policy, pretraining_from_dataset
from learning.online_report import STAGES, stage_times, summary_lines, write_outputs, write_png
from learning.online_result import (
    KAPPA_WINDOW,
    OnlineResult,
    episode_record,
    load_result,
    summarise,
    table_outcome,
)
from learning.online_step import StepRecord
from learning.workload import Workload
from manipulation.errors import BitesimError
from manipulation.primitives import ACTIONS
from manipulation.sim_process import LocalSimulator, SimulationProcess, result_of

# The online loop's public names, including those of its parts (config and plan, checkpoint
# file, presentation), so ``learning.online`` is the one module to import.
__all__ = [
    "CHECKPOINT_FILE", "CHECKPOINT_VERSION", "DEFAULT_ALPHA", "DEFAULT_C", "DEFAULT_PARAMS",
    "DEFAULT_W", "EXPERTS", "KAPPA_WINDOW", "STAGES", "OnlineConfig", "OnlineEpisode",
    "OnlineResult", "PlannedStep", "Pretraining", "build_policy", "episode_record",
    "load_result", "plan_online", "policy_config", "pretraining_from_dataset",
    "read_checkpoint", "stage_times", "step_seed", "summarise", "summary_lines", "table_outcome",
    "workload_model", "write_outputs",
]  # fmt: skip


# --------------------------------------------------------------------- the episode
def _now() -> float:
    return time.perf_counter()


def _step_info(p: PlannedStep, workload: Workload) -> StepInfo:
    """What the policy is told at planned step ``p`` with the workload in this state."""
    return StepInfo(
        t=p.t, item_index=p.item, first_trial=p.attempt == 0, query_cost=workload.query_cost()
    )


class OnlineEpisode:
    """One online episode (see the module docstring).

    ``out_dir`` gets the checkpoint, ``observations/step_NNN.png``, ``steps.csv`` and
    ``summary.json``; ``replay_dir`` (optional) a Meshcat HTML replay of every trial;
    ``progress(line)`` receives the live progress lines (default: print); ``simulator``
    renders and simulates (default: in this process; ``bitesim online`` passes a started
    :class:`~manipulation.sim_process.SimulationProcess`, which keeps Drake's memory apart
    from the learner's). ``observer`` (optional, a second started simulator) renders the
    observations and their contexts instead, ``observe_ahead`` planned steps ahead of the
    step that needs them (the plan fixes every step's piece, so they do not depend on the
    decisions), while ``simulator`` runs the trials: on two cores the render and the
    network then overlap the trial. Steps are the same bit for bit either way.
    """

    def __init__(
        self,
        config: OnlineConfig,
        context: ContextFn,
        expert: Expert,
        out_dir: str | Path,
        table: SuccessTable | None = None,
        pretraining: Pretraining | None = None,
        replay_dir: str | Path | None = None,
        progress: Callable[[str], None] | None = None,
        simulator: LocalSimulator | None = None,
        observer: LocalSimulator | None = None,
        observe_ahead: int = 2,
        speculate: bool = False,
    ):
        if config.expert != expert.name:
            raise BitesimError(f"config.expert is {config.expert!r}, the expert {expert.name!r}")
        self.config = config
        self.context = context
        self.expert = expert
        self.table = table
        self.pretraining = pretraining
        self.out = Path(out_dir)
        self.replay_dir = Path(replay_dir) if replay_dir is not None else None
        self.progress = progress or (lambda line: print(line, flush=True))
        self.simulator = simulator if simulator is not None else LocalSimulator()
        if observer is not None and observe_ahead < 1:
            raise BitesimError(f"observe_ahead: got {observe_ahead}; valid: >= 1 with an observer")
        self.observer = observer
        self.observe_ahead = observe_ahead
        self._pending: dict[int, Future] = {}  # step -> the observer's Future of its observation
        if speculate and observer is None:
            raise BitesimError("speculate: needs an observer (a second simulator) to run on")
        if speculate and replay_dir is not None:
            raise BitesimError("speculate: not with a replay_dir (replays record in this process)")
        self.speculate = speculate
        self._guess: tuple[int, int, Future, LocalSimulator] | None = None  # t, action, ...
        self._seen: dict[int, object] = {}  # step -> its observation, taken to guess its action
        self._busy: dict[LocalSimulator, list[Future]] = {}  # its unfinished work
        self.speculation = {"hits": 0, "misses": 0}
        self._last_step = self.config.n_steps  # the end of this run (a guess goes no further)
        self._context_given = False
        self.plan = plan_online(config)
        self.checkpoint_path = self.out / CHECKPOINT_FILE
        if table is not None:
            for food in config.foods:
                table.row(food)  # every food must be in the table (clear error early)
        self.steps: list[StepRecord] = []
        # Every step's scaled context, in rows allocated once for the whole episode (a
        # stack grown step by step reallocated it each step and fragmented the heap).
        self._context_rows = np.empty((config.n_steps, context.dim))
        self._n_contexts = 0
        self.policy = None
        self.workload = Workload(config.workload)

    # ------------------------------------------------------------- resources
    def resources(self) -> dict:
        return {
            "context": self.context.fingerprint(),
            "dim": int(self.context.dim),
            "pretraining": self.pretraining.fingerprint() if self.pretraining else None,
            "table": self.table.fingerprint() if self.table else None,
        }

    def scale_context(self, raw: np.ndarray) -> np.ndarray:
        """A context on the pretraining data's global scale (the replay's ``scaling=
        "global"``), or normalised to unit length without pretraining data."""
        raw = np.asarray(raw, dtype=np.float64)
        if self.pretraining is not None:
            return divide_by_scale(raw, self.pretraining.scale)
        return divide_by_scale(raw, float(np.linalg.norm(raw)))

    # ------------------------------------------------------------- state
    def start(self, resume: bool = False) -> None:
        """Build the policy fresh, or restore it (and the log) from the checkpoint."""
        if resume:
            if not self.checkpoint_path.is_file():
                raise BitesimError(f"--resume: no checkpoint in {self.out}")
            meta, arrays = read_checkpoint(self.checkpoint_path)
            if meta["config"] != self.config.to_dict():
                stored = meta["config"]
                mine = self.config.to_dict()
                diff = [k for k in mine if stored.get(k) != mine[k]]
                raise BitesimError(
                    f"{self.checkpoint_path}: made with another configuration (differs in: "
                    f"{', '.join(diff)})"
                )
            if meta["resources"] != self.resources():
                diff = [k for k, v in self.resources().items() if meta["resources"].get(k) != v]
                raise BitesimError(
                    f"{self.checkpoint_path}: made with other {', '.join(diff)} "
                    "(context function, pretraining data or success table)"
                )
            self.workload.v = float(meta["workload_v"])
            self.steps = [StepRecord.from_dict(d) for d in meta["steps"]]
            stored = arrays["contexts"]
            if (
                len(self.steps) != int(meta["t"])
                or stored.shape != (len(self.steps), self.context.dim)
                or len(self.steps) > self.config.n_steps
            ):
                raise BitesimError(f"{self.checkpoint_path}: inconsistent checkpoint")
            # The policy as it was: pretrained afresh, then the logged updates in order (the
            # same arithmetic on the same numbers), then its Generator's stored state.
            self.policy = build_policy(self.config, self.context.dim, self.pretraining)
            for step, x in zip(self.steps, stored, strict=True):
                self.policy.update(x, step.executed, float(step.success))
            self.policy.rng.bit_generator.state = meta["rng"]
            self._context_rows[: len(stored)] = stored
            self._n_contexts = len(stored)
            return
        if self.checkpoint_path.exists():
            raise BitesimError(
                f"{self.out} already holds an episode ({CHECKPOINT_FILE}); continue it with "
                "--resume, or choose another --out (or --overwrite)"
            )
        self.policy = build_policy(self.config, self.context.dim, self.pretraining)

    def save(self) -> None:
        meta = {
            "version": CHECKPOINT_VERSION,
            "config": self.config.to_dict(),
            "resources": self.resources(),
            "t": len(self.steps),
            "n_steps": self.config.n_steps,
            "workload_v": self.workload.v,
            "rng": self.policy.rng.bit_generator.state,
            "steps": [s.to_dict() for s in self.steps],
        }
        # The step's context is written first: the metadata that counts it comes after.
        self.out.mkdir(parents=True, exist_ok=True)
        write_context(self.checkpoint_path, self._n_contexts - 1, self.contexts[-1])
        atomic_savez(self.checkpoint_path, {"meta": np.array(json.dumps(meta))})

    @property
    def contexts(self) -> np.ndarray:
        """The scaled contexts of the steps done, one row per step."""
        return self._context_rows[: self._n_contexts]

    def prepare(self, max_steps: int | None = None) -> int:
        """Build, and render once on, the kept stations the next ``max_steps`` steps
        (default: the rest of the episode) will render and act on, before the first of them:
        no step then builds a station or renders on one for the first time (~35 MB each that
        Drake keeps, taken before the episode instead of during it). Steps are the same bit
        for bit with or without it. Returns how many stations were built."""
        self._use_context()
        todo = self.plan[len(self.steps) :]
        todo = todo if max_steps is None else todo[:max_steps]
        trials = [(p.scene, p.food, p.seed) for p in todo]
        # With an observer the simulator only runs trials, unless it speculates (then both
        # render and simulate): its stations are not rendered on.
        renders = self.observer is None or self.speculate
        return sum(
            self._on_each(lambda sim: sim.prepare(trials, render=renders or sim is self.observer))
        )

    def _on_each(self, call: Callable) -> list:
        """``call(simulator)`` for the simulator and the observer, if there is one: at the
        same time where both are child processes (each builds its own stations)."""
        sims = [self.simulator] + ([self.observer] if self.observer else [])
        if len(sims) == 2 and all(isinstance(s, SimulationProcess) for s in sims):
            with ThreadPoolExecutor(1) as pool:
                other = pool.submit(call, sims[1])
                return [call(sims[0]), other.result()]
        return [call(sim) for sim in sims]

    def _use_context(self) -> None:
        """Give the simulator that renders (the observer, if there is one) the context
        function once: it computes each observation's context where it renders (for a
        simulation process, in the child)."""
        if not self._context_given:
            if self.speculate:  # both render
                self._on_each(lambda sim: sim.use_context(self.context))
            else:
                (self.observer or self.simulator).use_context(self.context)
            self._context_given = True

    def _observation(self, t: int):
        """Step t's observation: from the observer, which is kept ``observe_ahead`` planned
        steps ahead (bounded by the episode's end), or rendered now by the simulator
        (speculating: the one taken to guess its action, or rendered now by the idler)."""
        p = self.plan[t]
        if self.speculate:
            if t in self._seen:
                return self._seen.pop(t)
            return result_of(self._send(self._idler(), "submit_observe_context", p.scene,
                                         p.food, p.seed))  # fmt: skip
        if self.observer is None:
            return self.simulator.observe_context(p.scene, p.food, p.seed)
        last = min(t + self.observe_ahead, self.config.n_steps)
        for k in range(t, last):
            if k not in self._pending:
                q = self.plan[k]
                self._pending[k] = self.observer.submit_observe_context(q.scene, q.food, q.seed)
        return result_of(self._pending.pop(t))

    # ------------------------------------------------------------- speculation
    def _send(self, simulator: LocalSimulator, method: str, *args) -> Future:
        """Submit work to ``simulator`` and note it as that simulator's until done."""
        future = getattr(simulator, method)(*args)
        self._load(simulator)  # forget what it has finished
        self._busy[simulator].append(future)
        return future

    def _load(self, simulator: LocalSimulator) -> int:
        work = [f for f in self._busy.get(simulator, []) if not f.done()]
        self._busy[simulator] = work
        return len(work)

    def _idler(self, avoid: LocalSimulator | None = None) -> LocalSimulator:
        """The simulator with the least unfinished work (not ``avoid``, when there are two)."""
        pair = [self.simulator, self.observer]
        if avoid is not None:
            return pair[1] if pair[0] is avoid else pair[0]
        return min(pair, key=self._load)

    def _speculative_trial(self, t: int, action: int, queried: bool):
        """Step t's trial with ``action``: the guess already running, if it guessed this
        action, else started now; while it runs, the other simulator renders step t + 1 and
        starts the trial of the action step t + 1 is likely to execute (:meth:`_guess_action`).
        A trial's record depends only on its scene, food, action and seed, so steps are the
        same bit for bit; a wrong guess costs only the other core's time."""
        p = self.plan[t]
        guess, self._guess = self._guess, None
        if guess is not None and guess[0] == t and guess[1] == action:
            self.speculation["hits"] += 1
            future, runner = guess[2], guess[3]
        else:
            self.speculation["misses"] += guess is not None
            runner = self._idler()
            future = self._send(runner, "submit_trial", p.scene, p.food, ACTIONS[action], p.seed)
        if t + 1 < self._last_step:
            other = self._idler(avoid=runner)
            q = self.plan[t + 1]
            seen = result_of(self._send(other, "submit_observe_context", q.scene, q.food, q.seed))
            self._seen[t + 1] = seen
            likely = self._guess_action(t + 1, self.scale_context(seen.context), queried)
            spec = self._send(other, "submit_trial", q.scene, q.food, ACTIONS[likely], q.seed)
            self._guess = (t + 1, likely, spec, other)
        return result_of(future)

    def _guess_action(self, t: int, x: np.ndarray, queried_before: bool) -> int:
        """The action step t is likely to execute: the policy's decision on its context x
        now, not yet updated with step t - 1's reward, at the query cost step t will see
        (the workload after step t - 1, which ``queried_before`` or not); a query's answer
        from an expert that knows it before it is asked (the oracle), else the robot's own
        likely action."""
        p = self.plan[t]
        workload = copy.deepcopy(self.workload)
        workload.step(queried_before)
        choice = self.policy.likely_decision(x, _step_info(p, workload))
        if choice != QUERY:
            return int(choice)
        answer = getattr(self.expert, "likely_answer", None)
        if answer is not None:
            return int(answer(p.food))
        return int(self.policy.likely_decision(x))

    @property
    def finished(self) -> bool:
        return len(self.steps) >= self.config.n_steps

    # ------------------------------------------------------------- one step
    def step(self) -> dict:
        """Run the next step and checkpoint; returns its log entry."""
        p = self.plan[len(self.steps)]
        cfg = self.config
        times = dict.fromkeys(STAGES, 0.0)
        tic = _now()
        self._use_context()
        seen = self._observation(p.t)
        rgb = seen.rgb
        x = self.scale_context(seen.context)
        image = self.out / "observations" / f"step_{p.t:03d}.png"
        write_png(image, rgb)
        if self.observer is None:
            # The simulator's own times of the render and the context; the rest of the call
            # (the transfer from a simulation process, the scaling, the PNG) counts as render.
            times["features"] = seen.context_s
            times["render"] = _now() - tic - seen.context_s
        else:
            # Rendered ahead: what the step waited for (its context included) is the render.
            times["render"] = _now() - tic

        tic = _now()
        info = _step_info(p, self.workload)
        choice = self.policy.decide(x, info)
        gap = getattr(self.policy, "last_gap", float("nan"))
        threshold = getattr(self.policy, "last_threshold", float("nan"))
        times["decide"] = _now() - tic
        queried = choice == QUERY
        skipped = False
        answer = None
        if queried:
            tic = _now()
            query = Query(p.t, cfg.n_steps, p.item, p.attempt, cfg.attempts, p.food, p.scene,
                          image, rgb)  # fmt: skip
            answer = self.expert.answer(query)
            times["expert"] = _now() - tic
            if answer is None:  # "skip": the robot acts on its own (argmax UCB)
                skipped = True
                tic = _now()
                action = self.policy.robot_action(x)
                times["decide"] += _now() - tic
            else:
                action = int(answer)
        else:
            action = int(choice)

        if self.replay_dir is not None:
            from manipulation.replay import record_trial_html

            path = self.replay_dir / f"step_{p.t:03d}_{p.food}_{ACTIONS[action]}.html"
            record, _ = record_trial_html(path, p.scene, p.food, ACTIONS[action], p.seed)
        elif self.speculate:
            record = self._speculative_trial(p.t, action, queried)
        else:
            record = self.simulator.trial(p.scene, p.food, ACTIONS[action], p.seed)
        times["plan"] = record.wall_build_s + record.wall_plan_s
        times["simulate"] = record.wall_sim_s
        reward = float(record.success)

        tic = _now()
        self.policy.update(x, action, reward)
        times["decide"] += _now() - tic
        cost = self.workload.step(queried)

        s_table, best_hit, oracle = table_outcome(self.table, p.food, action)
        entry = StepRecord(
            **asdict(p),
            decision="query" if queried else ACTIONS[choice],
            queried=queried,
            skipped=skipped,
            answer=None if answer is None else ACTIONS[answer],
            executed=action,
            action=ACTIONS[action],
            success=bool(record.success),
            reason=record.reason,
            query_cost=info.query_cost,
            gap=gap,
            threshold=threshold,
            cost=cost,
            v=self.workload.v,
            s_table=s_table,
            best_hit=best_hit,
            oracle=oracle,
            peak_force_n=record.peak_force_n,
        )
        self.steps.append(entry)
        self._context_rows[self._n_contexts] = x
        self._n_contexts += 1
        # Wall times are the only entries that differ between runs; the checkpoint gets
        # every stage but its own write.
        entry.wall = {k: round(v, 6) for k, v in times.items()}
        tic = _now()
        self.save()
        entry.wall["checkpoint"] = round(_now() - tic, 6)
        return entry

    def progress_line(self, entry: StepRecord) -> str:
        cfg = self.config
        done = self.steps
        r_task = metrics.r_task(np.array([s.success for s in done], dtype=float))
        r_cl = metrics.r_cl_item(np.array([s.cost for s in done]), np.array([s.item for s in done]))
        m_wt = metrics.m_wt(cfg.w_task, r_task, r_cl)
        if entry.queried:
            how = "query -> skip, robot " if entry.skipped else "query -> expert "
            chosen = how + entry.action
        else:
            chosen = "robot " + entry.action
        why = ""
        if np.isfinite(entry.gap):
            sign = ">" if entry.gap > entry.threshold else "<="
            why = f"gap {entry.gap:.3f} {sign} w*c_CL {entry.threshold:.3f}  "
        outcome = "success" if entry.success else f"failure ({entry.reason})"
        item = f"item {entry.item + 1} {entry.food}/{entry.scene} #{entry.attempt + 1}:"
        return (
            f"[{entry.t + 1:>3}/{cfg.n_steps}] {item:34s} {why}{chosen:27s} "
            f"{outcome:22s} v_t {entry.v:.4f}  r_task {r_task:.3f}  r_CL {r_cl:.4f}  "
            f"M_wt {m_wt:.4f}  ({sum(entry.wall.values()):.1f} s)"
        )

    # ------------------------------------------------------------- the loop
    def run(self, resume: bool = False, max_steps: int | None = None) -> OnlineResult:
        """Run (or continue) the episode; ``max_steps`` stops after that many steps of this
        call (the checkpoint keeps the rest for ``resume``)."""
        self.start(resume)
        if resume:
            self.progress(
                f"resuming {self.checkpoint_path}: {len(self.steps)}/{self.config.n_steps} "
                "steps done"
            )
        self.prepare(max_steps)
        n = self.config.n_steps
        self._last_step = n if max_steps is None else min(n, len(self.steps) + max_steps)
        ran = 0
        while not self.finished and (max_steps is None or ran < max_steps):
            entry = self.step()
            ran += 1
            self.progress(self.progress_line(entry))
        if self.speculate:
            hits, misses = self.speculation["hits"], self.speculation["misses"]
            self.progress(
                f"speculative trials: {hits} of {hits + misses} guessed the step's action"
            )
        return self.result()

    def result(self) -> OnlineResult:
        finished = self.finished
        summary = summarise(self.steps, self.config, self.table is not None) if finished else {}
        result = OnlineResult(
            self.config, self.steps, summary, self.policy, self.contexts.copy(), finished
        )
        if finished:
            result.files = write_outputs(result, self.out)
        return result
