"""``bitesim online`` as a library call: :class:`OnlineOptions` (every option of the
command, typed) and :func:`run_online`, which loads the resources the options name (the
context function, the pretraining data, the success table), builds or resumes the episode,
runs it with live progress and prints its summary. The CLI only parses into OnlineOptions;
``bitesim demo`` and ``bench/bench_online.py`` call :func:`run_online` directly."""

from __future__ import annotations

import os
from dataclasses import dataclass, fields
from pathlib import Path

from learning.shipped import CONTEXTS as SHIPPED_CONTEXTS
from learning.shipped import DATASET_DIR as SHIPPED_DATASET_DIR
from learning.shipped import ROOT, has_trial_dataset
from learning.shipped import TRIALS as SHIPPED_TRIALS
from learning.shipped import WEIGHTS as SHIPPED_WEIGHTS

# How many trials the child process that renders, computes contexts and simulates runs
# before a fresh one replaces it (manipulation/sim_process.py). Measured over 500 steps
# (docs/benchmarks.md, "The online loop's memory: the contexts in the child"): every 50
# trials +44 MB after step 10 at ~5% of the wall time in replacements (~10 s each), every
# 100 +52 and +68 MB at ~2.5%; the bound is 50 MB.
TRIALS_PER_CHILD = 50
# How many steps ahead a second child renders the observations and their contexts while the
# first simulates; 0: one child does both (docs/benchmarks.md, "The online loop: observations
# rendered ahead"). On this project's 2 vCPUs a 500-step episode ran 0.96 of the one-child
# time with it, and grew 56 MB after step 10 against 36 MB (the bound is 50), so it is off
# by default; 100 steps without replacements ran 0.87 of the one-child time.
OBSERVE_AHEAD = 0
# A second child runs the next step's likely trial while the step's own runs (--speculate),
# by default wherever this process may use at least this many CPUs: over 500 steps on this
# project's 2 vCPUs 0.59 s a step against 0.95 s with one child, the guess right for 479 of
# 499 steps, RSS +37 MB after step 10 (docs/benchmarks.md, "The online loop: speculative
# trials"). On one CPU the two children would only share it.
SPECULATE_MIN_CPUS = 2

DEFAULT_OUT = Path("out/online")
# Options that make up the OnlineConfig: with --resume, the stored value is used unless the
# option is given, and a given value must equal the stored one.
CONFIG_OPTIONS = (
    "method", "param", "alpha", "w_task", "workload", "foods", "scenes", "items",
    "attempts", "seed", "expert", "pretrain",
)  # fmt: skip


@dataclass(frozen=True)
class OnlineOptions:
    """Every option of ``bitesim online``; None means the documented default (on
    ``resume``: the checkpoint's value). See ``bitesim online --help``."""

    method: str | None = None
    param: float | None = None
    alpha: float | None = None
    w_task: float | None = None
    workload: str | None = None
    pretrain: str | None = None
    foods: tuple[str, ...] | list[str] | None = None
    scenes: tuple[str, ...] | list[str] | None = None
    items: int | None = None
    attempts: int | None = None
    seed: int | None = None
    expert: str | None = None
    preview: str = "auto"
    success_table: Path | None = None
    context: str = "auto"
    weights: Path | None = None
    bandit_trials: Path | None = None
    bandit_contexts: Path | None = None
    dataset: Path | None = None
    out: Path = DEFAULT_OUT
    replay: Path | None = None
    resume: bool = False
    overwrite: bool = False
    max_steps: int | None = None
    force: bool = False
    trials_per_child: int = TRIALS_PER_CHILD
    spare_lead: int | None = None  # None: SimulationProcess's own default
    observe_ahead: int | None = None  # None: OBSERVE_AHEAD, or 0 with in_process
    speculate: bool | None = None  # None: speculating(), on with two cores and children
    in_process: bool = False

    @classmethod
    def from_namespace(cls, args) -> OnlineOptions:
        """The options of a parsed ``bitesim online`` command line."""
        return cls(**{f.name: getattr(args, f.name) for f in fields(cls)})


def shipped(path: Path) -> Path:
    """A shipped-data path, resolved from the repository root (not the working directory)."""
    return path if path.is_absolute() else ROOT / path


def load_context(args, stored: str | None = None):
    """The context function the options select (``stored``: a checkpoint's fingerprint,
    which decides ``--context auto`` on resume)."""
    from learning.contexts import context_function

    weights = shipped(args.weights or SHIPPED_WEIGHTS)
    kind = args.context
    if kind == "auto":
        if stored is not None:
            kind = "pixels" if stored.startswith("pixels") else "network"
        elif args.weights is None and not has_trial_dataset():
            kind = "pixels"  # nothing to train the network on
        else:
            kind = "network"
    if kind == "pixels":
        return context_function(kind)
    if args.weights is None:
        from learning.shipped import ensure_bandit_data

        ensure_bandit_data()
    # The network's scene input: as in the trial table its contexts belong to.
    scene_index = None
    trials = shipped(args.bandit_trials or SHIPPED_TRIALS)
    if trials.is_file():
        from learning.bandit_data import read_table
        from learning.contexts import scene_index_of

        scene_index = scene_index_of(read_table(trials, "a .parquet or .csv trial table"))
    return context_function(kind, weights, scene_index)


def load_pretraining(args, context):
    """(Pretraining or None, a note on what was used or what is missing)."""
    from learning.contexts import PixelContext
    from learning.online import Pretraining, pretraining_from_dataset

    if isinstance(context, PixelContext):
        root = shipped(args.dataset or SHIPPED_DATASET_DIR)
        if not (root / "manifest.json").is_file():
            return None, f"no pretraining data: no dataset at {root}"
        from manipulation.dataset import load_dataset

        pre = pretraining_from_dataset(load_dataset(root), context)
        return pre, f"pretraining data: pixel contexts of {root} ({pre.data.n_rows} trials)"
    from learning import bandit_data

    trials = shipped(args.bandit_trials or SHIPPED_TRIALS)
    contexts = shipped(args.bandit_contexts or SHIPPED_CONTEXTS)
    missing = [str(p) for p in (trials, contexts) if not p.is_file()]
    if missing:
        return None, f"no pretraining data: missing {', '.join(missing)}"
    data = bandit_data.load_trials(trials, contexts)
    return Pretraining(data, str(contexts)), f"pretraining data: {contexts} ({data.n_rows} trials)"


def load_table(args, needed: bool):
    """The success table, or None (with a note) when the expert does not need one."""
    from learning.experts import load_success_table
    from manipulation.errors import BitesimError

    try:
        return load_success_table(shipped(args.success_table) if args.success_table else None)
    except BitesimError:
        if needed:
            raise
        return None


def build_config(args, stored=None, table=None, has_pretraining: bool = False):
    """The OnlineConfig of the options (on resume: the stored one, checked against the
    options given)."""
    from learning import online
    from manipulation.errors import BitesimError
    from manipulation.foods import food_names

    if stored is not None:
        base = stored
        clash = []
        for opt in CONFIG_OPTIONS:
            given = getattr(args, opt)
            if given is None:
                continue
            value = _stored_value(stored, opt)
            if (list(given) if isinstance(given, (list, tuple)) else given) != value:
                clash.append(f"--{opt.replace('_', '-')} {given} (stored: {value})")
        if clash:
            raise BitesimError(
                "--resume: the checkpoint's episode differs: " + "; ".join(clash)
                + " (drop these options, or start a new episode elsewhere)"
            )  # fmt: skip
        return base
    method = args.method or "LinUCB-QG"
    policy = online.policy_config(
        method, alpha=online.DEFAULT_ALPHA if args.alpha is None else args.alpha, param=args.param
    )
    if args.foods:
        foods = tuple(args.foods)
    elif table is not None:
        foods = tuple(f for f in table.validation_foods() if f in food_names())
        if not foods:
            raise BitesimError(f"the success table {table.source} has no D_v food; use --foods")
    else:
        foods = tuple(food_names())
    kwargs = dict(
        foods=foods,
        method=method,
        policy=policy,
        w_task=0.7 if args.w_task is None else args.w_task,
        workload=online.workload_model(args.workload or "main"),
        items=4 if args.items is None else args.items,
        attempts=3 if args.attempts is None else args.attempts,
        seed=0 if args.seed is None else args.seed,
        expert=args.expert or "oracle",
        pretrain=args.pretrain or ("TA_or_TV" if has_pretraining else "none"),
    )
    if args.scenes:
        kwargs["scenes"] = tuple(args.scenes)
    return online.OnlineConfig(**kwargs)


def _stored_value(config, opt: str):
    if opt == "param":  # c of Exp-Decay, w of LinUCB-QG, none for LinUCB
        return getattr(config.policy, "c", getattr(config.policy, "w", None))
    if opt == "alpha":
        return config.linucb.alpha
    if opt == "workload":
        return config.workload.name
    value = getattr(config, opt)
    return list(value) if isinstance(value, tuple) else value


def make_expert(config, table, preview: str):
    from learning.experts import HumanExpert, OracleExpert

    if config.expert == "oracle":
        return OracleExpert(table)
    return HumanExpert(preview=preview)


def check_input_paths(args: OnlineOptions) -> None:
    """Every input path the user named exists and is of its kind (only the shipped
    defaults may be missing: then the loop says what it goes without)."""
    from manipulation.user_input import input_dataset, input_file, read_npy, read_table

    for option, valid in (
        ("weights", "a network weights file (.pt)"),
        ("bandit_trials", "a .parquet or .csv trial table"),
        ("bandit_contexts", "a .npy context array"),
    ):
        if getattr(args, option) is not None:
            input_file(shipped(getattr(args, option)), "--" + option.replace("_", "-"), valid)
    # Their contents too, before anything is built from them (or instead of them).
    if args.bandit_trials is not None:
        read_table(shipped(args.bandit_trials), "--bandit-trials", "a .parquet or .csv trial table")
    if args.bandit_contexts is not None:
        read_npy(shipped(args.bandit_contexts), "--bandit-contexts", "a .npy context array")
    if args.success_table is not None and not shipped(args.success_table).is_dir():
        input_file(
            shipped(args.success_table), "--success-table", "a dataset directory or trial table"
        )
    if args.dataset is not None:
        input_dataset(shipped(args.dataset), "--dataset")


def run_online(args: OnlineOptions):
    """Run (or resume) the episode the options describe; returns its OnlineResult. One
    episode writes to an output directory at a time (a second is refused with the first's
    pid)."""
    from manipulation.errors import BitesimError

    if args.max_steps is not None and args.max_steps < 1:
        raise BitesimError(f"--max-steps must be >= 1, got {args.max_steps}")
    check_input_paths(args)
    if args.resume and args.overwrite:
        raise BitesimError("--resume and --overwrite exclude each other")
    observe_ahead(args)  # --observe-ahead with --in-process fails here, before any work
    speculating(args)  # and --speculate with what it cannot work with
    if not args.resume:
        from dataclasses import fields as dataclass_fields

        from learning.online_config import OnlineConfig
        from manipulation.user_input import MAX_ONLINE_STEPS_UNFORCED, check_run_size

        default = {f.name: f.default for f in dataclass_fields(OnlineConfig)}
        items = default["items"] if args.items is None else args.items
        attempts = default["attempts"] if args.attempts is None else args.attempts
        if isinstance(items, int) and isinstance(attempts, int):  # else OnlineConfig says
            check_run_size("items x attempts", items * attempts,
                           MAX_ONLINE_STEPS_UNFORCED, args.force)  # fmt: skip
    from learning.online_checkpoint import CHECKPOINT_FILE

    if args.resume and not (args.out / CHECKPOINT_FILE).is_file():
        raise BitesimError(f"--resume: no checkpoint in {args.out}")
    return _run_online(args)


def speculating(args: OnlineOptions) -> bool:
    """Whether a second child runs the next step's likely trial (``--speculate``): as
    given, else on where it can help: child processes, no replay, no --observe-ahead, and
    at least two CPUs for this process (steps are the same either way). A clear error for
    ``--speculate`` with an option it cannot work with."""
    from manipulation.errors import BitesimError

    if args.speculate is None:
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        return bool(
            not args.in_process and args.replay is None and not args.observe_ahead
            and (cpus or 1) >= SPECULATE_MIN_CPUS
        )  # fmt: skip
    if args.speculate and args.in_process:
        raise BitesimError(
            "--speculate needs the child processes (it runs a guessed trial in the second "
            "one); with --in-process everything runs in this process"
        )
    if args.speculate and args.replay is not None:
        raise BitesimError(
            "--speculate cannot be combined with --replay (a replay records each trial in "
            "this process)"
        )
    if args.speculate and args.observe_ahead:
        raise BitesimError(
            f"--speculate and --observe-ahead {args.observe_ahead}: choose one (both use the "
            "second child; speculating, it renders the next step itself)"
        )
    return args.speculate


def observe_ahead(args: OnlineOptions) -> int:
    """How many steps ahead a second child observes (0: none); a clear error for a count
    given with ``--in-process``, where nothing runs beside the loop."""
    from manipulation.errors import BitesimError

    if args.observe_ahead is None:
        return 0 if args.in_process else OBSERVE_AHEAD
    if args.in_process and args.observe_ahead > 0:
        raise BitesimError(
            f"--observe-ahead {args.observe_ahead} needs the child processes; with "
            "--in-process everything runs in this process (valid there: 0)"
        )
    return args.observe_ahead


def _run_online(args: OnlineOptions):
    import contextlib
    import shutil

    from learning import online
    from manipulation.atomic import DirectoryLock
    from manipulation.errors import BitesimError
    from manipulation.sim_process import LocalSimulator, SimulationProcess

    checkpoint = args.out / online.CHECKPOINT_FILE
    stored = stored_context = None
    if args.resume:
        if not checkpoint.is_file():
            raise BitesimError(f"--resume: no checkpoint in {args.out}")
        meta, _ = online.read_checkpoint(checkpoint)
        stored = online.OnlineConfig.from_dict(meta["config"])
        stored_context = meta["resources"]["context"]
    elif checkpoint.exists() and not args.overwrite:
        raise BitesimError(
            f"{args.out} already holds an episode; continue it with --resume, or start "
            "over with --overwrite (or choose another --out)"
        )

    if stored is None:
        # Every number and name the options give, checked before any resource is loaded
        # (the network and its contexts may have to be built first: minutes of work).
        build_config(args)
    expert_name = (stored.expert if stored else None) or args.expert or "oracle"
    table = load_table(args, needed=expert_name == "oracle")
    context = load_context(args, stored_context)
    named = any(p is not None for p in (args.bandit_trials, args.bandit_contexts, args.dataset))
    if (stored.pretrain if stored else args.pretrain) == "none" and not named:
        # The shipped data is read only when it is used (named data still sets the scale).
        pretraining, note = None, "no pretraining (--pretrain none)"
    else:
        pretraining, note = load_pretraining(args, context)
    config = build_config(args, stored, table, pretraining is not None)
    if config.pretrain != "none" and pretraining is None:
        raise BitesimError(f"--pretrain {config.pretrain}: {note}")
    if config.pretrain == "none":
        pretraining_note = note + "; the policy starts without pretraining"
    else:
        pretraining_note = note
    print(f"bitesim online: {config.describe()}")
    print(f"  foods: {', '.join(config.foods)}; scenes: {', '.join(config.scenes)}")
    print(f"  contexts: {context.name}")
    print(f"  {pretraining_note}")
    print(f"  success table: {table.source if table else 'none (no oracle metrics)'}")
    # Everything above only read; from here on one episode writes to --out at a time.
    with DirectoryLock(args.out, "bitesim online"):
        if not args.resume and checkpoint.exists():  # --overwrite: start over
            checkpoint.unlink()
            shutil.rmtree(args.out / "observations", ignore_errors=True)
        # Drake in a child process of its own unless asked otherwise (sim_process.py).
        ahead = observe_ahead(args)
        speculate = speculating(args)
        observer = None
        if args.in_process:
            simulator = LocalSimulator()
        else:
            lead = {} if args.spare_lead is None else {"spare_lead_trials": args.spare_lead}
            simulator = SimulationProcess(trials_per_child=args.trials_per_child, **lead)
            if ahead or speculate:
                # Speculating, the second child runs trials too: it counts them as the first.
                counts = "trials" if speculate else "observations"
                observer = SimulationProcess(
                    trials_per_child=args.trials_per_child, counts=counts, **lead
                )
        with simulator, observer or contextlib.nullcontext():
            episode = online.OnlineEpisode(
                config,
                context,
                make_expert(config, table, args.preview),
                args.out,
                table=table,
                pretraining=pretraining,
                replay_dir=args.replay,
                simulator=simulator,
                observer=observer,
                observe_ahead=max(ahead, 1),
                speculate=speculate,
            )
            result = episode.run(resume=args.resume, max_steps=args.max_steps)
    if not result.finished:
        print(
            f"stopped after {len(result.steps)}/{config.n_steps} steps; continue with "
            f"`bitesim online --out {args.out} --resume`"
        )
        return result
    print()
    for line in online.summary_lines(result):
        print(line)
    stages = online.stage_times(result.steps)
    total = sum(stages.values())
    # Speculating, a guessed step's plan and simulate ran in the second child during the
    # step before: the stages then add up to more than the episode's wall time.
    overlap = (
        " (guessed trials ran during the step before: the stages overlap)" if speculate else ""
    )
    print(
        "wall time per stage (s): "
        + ", ".join(f"{k} {v:.1f}" for k, v in stages.items())
        + f"; sum {total:.1f}{overlap}"
    )
    print(f"written: {', '.join(str(p) for p in result.files)}; checkpoint {checkpoint}")
    if args.replay:
        print(f"replays: {args.replay}/step_*.html")
    return result
