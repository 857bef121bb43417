"""``bitesim online``: run an online episode: render, context, decide/ask, simulate, learn.

Food items arrive one by one; for each attempt the wrist camera's view is rendered and
turned into a context, the policy chooses a robot action or asks the expert (the oracle of
the success table, or you at the terminal), the action is planned and simulated in Drake and
its success label is the reward. Live progress per step, a summary at the end; the state is
checkpointed after every step (continue an interrupted episode with --resume).

The command parses its options into :class:`learning.online_run.OnlineOptions` and calls
:func:`learning.online_run.run_online`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from learning.bandits.registry import methods
from learning.cli import options
from learning.online_config import DEFAULT_ALPHA, DEFAULT_C, DEFAULT_W
from learning.online_run import (
    DEFAULT_OUT,
    OBSERVE_AHEAD,
    SPECULATE_MIN_CPUS,
    TRIALS_PER_CHILD,
)
from learning.shipped import CONTEXTS as SHIPPED_CONTEXTS
from learning.shipped import DATASET_DIR as SHIPPED_DATASET_DIR
from learning.shipped import TRIALS as SHIPPED_TRIALS
from learning.shipped import WEIGHTS as SHIPPED_WEIGHTS


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("policy")
    g.add_argument("--method", choices=methods(), default=None,
                   help="policy (default LinUCB-QG)")  # fmt: skip
    g.add_argument("--param", type=float, default=None,
                   help=f"c of Exp-Decay (default {DEFAULT_C:g}) or w of LinUCB-QG "
                   f"(default {DEFAULT_W:g}), the evaluation's choices; "
                   "docs/paper_comparison.md")  # fmt: skip
    g.add_argument("--alpha", type=float, default=None,
                   help=f"LinUCB alpha (default {DEFAULT_ALPHA:g}, the evaluation's tuned "
                   "alpha)")  # fmt: skip
    g.add_argument("--w-task", type=float, default=None, help="w_task in (0, 1) (default 0.7)")
    g.add_argument("--workload", choices=("main", "delayed"), default=None,
                   help="workload model (default main)")  # fmt: skip
    g.add_argument("--pretrain", choices=("none", "TV", "TA_or_TV", "TA_or_VS"), default=None,
                   help="pretrain on the dataset's foods whose best pitch is in this set "
                   "(default TA_or_TV when there is pretraining data, else none)")  # fmt: skip
    e = p.add_argument_group("episode")
    e.add_argument("--foods", nargs="+", default=None,
                   help="foods the items are drawn from (default: D_v of the success table, "
                   "the foods whose best pitch is VS; all foods without a table)")  # fmt: skip
    e.add_argument("--scenes", nargs="+", default=None, help="scenes (default: all)")
    e.add_argument("--items", type=int, default=None, help="food items (default 4)")
    e.add_argument("--attempts", type=int, default=None, help="attempts per item (default 3)")
    options.add_seed(e, default=None)
    e.add_argument("--expert", choices=("oracle", "human"), default=None,
                   help="who answers queries (default oracle)")  # fmt: skip
    e.add_argument("--preview", choices=("auto", "color", "ascii", "none"), default="auto",
                   help="terminal preview of the observation for --expert human")  # fmt: skip
    d = p.add_argument_group("data")
    d.add_argument("--success-table", type=Path, default=None, metavar="PATH",
                   help="the oracle's success table: a dataset directory, a trial table, or "
                   "`bitesim report`'s success_rates.csv / pooled_rates.json (default: the "
                   f"shipped {SHIPPED_DATASET_DIR})")  # fmt: skip
    d.add_argument("--context", choices=("auto", "network", "pixels"), default="auto",
                   help="context function: the trained network, or block-averaged pixels "
                   "(default auto: the network; without --weights, the one trained on the "
                   "shipped dataset, built on first use)")  # fmt: skip
    options.add_path(d, "--weights", None, "network weights", "FILE", SHIPPED_WEIGHTS)
    options.add_path(d, "--bandit-trials", None, "pretraining trial table for the network",
                     "FILE", SHIPPED_TRIALS)  # fmt: skip
    options.add_path(d, "--bandit-contexts", None, "its contexts", "FILE", SHIPPED_CONTEXTS)
    options.add_path(d, "--dataset", None, "trial dataset whose observations give the pixel "
                     "contexts' pretraining data", "DIR", SHIPPED_DATASET_DIR)  # fmt: skip
    o = p.add_argument_group("output")
    options.add_path(o, "--out", DEFAULT_OUT, "checkpoint, observations, steps.csv, summary.json")
    options.add_path(o, "--replay", None, "write a Meshcat HTML replay of every trial into DIR")
    options.add_flag(o, "--resume", "continue the episode checkpointed in --out")
    options.add_flag(o, "--overwrite", "start over even if --out holds an episode")
    options.add_flag(o, "--force", "allow an episode of more than 5000 steps (items x attempts)")
    options.add_count(
        o,
        "--trials-per-child",
        TRIALS_PER_CHILD,
        "replace the child process "
        "that renders, computes contexts and simulates after N trials (keeps Drake's and "
        "torch's memory bounded; the next child gets ready during the last --spare-lead)",
    )
    o.add_argument(
        "--spare-lead",
        type=options.integer(0),
        default=None,
        metavar="N",
        help="start the replacement child N trials before it takes over, beside the working "
        "one (no wait at the swap, twice the child's memory for those trials; 0: start it "
        "at the swap) (default 5, manipulation.sim_process.SPARE_LEAD_TRIALS)",
    )
    o.add_argument(
        "--observe-ahead",
        type=options.integer(0),
        default=None,
        metavar="N",
        help="render the observations and their contexts in a second child process, N "
        "steps ahead of the step that needs them, while the first simulates (same steps bit "
        "for bit, for a second child's memory; instead of --speculate, which is faster "
        f"where it runs) (default {OBSERVE_AHEAD})",
    )
    o.add_argument(
        "--speculate",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="while a step's trial runs, a second child process renders the next step and "
        "starts the trial of the action the step is likely to execute (the policy's "
        "decision before its update; a likely query's answer from the oracle); the next "
        "step uses it if it executes that action (same steps bit for bit: a trial depends "
        "only on its piece, action and seed; a wrong guess costs the second core's time) "
        f"(default: on with >= {SPECULATE_MIN_CPUS} CPUs, child processes, no --replay and "
        "no --observe-ahead; a second child's memory, ~800 MB)",
    )
    options.add_flag(
        o,
        "--in-process",
        "render and simulate in this process, not in a child "
        "process of their own (Drake's memory then shares the learner's heap; no "
        "--observe-ahead or --speculate)",
    )
    o.add_argument(
        "--max-steps",
        type=int,
        default=None,
        metavar="N",
        help="stop after N steps of this run (continue later with --resume)",
    )
    p.set_defaults(func=run, output_dirs=("out", "replay"))


def run(args: argparse.Namespace) -> int:
    from learning.online_run import OnlineOptions, run_online

    run_online(OnlineOptions.from_namespace(args))
    return 0
