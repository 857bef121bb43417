"""Benchmark of the online loop (``bitesim online``): steps per minute and where the time
goes per step (render, features, decide, expert, plan, simulate, checkpoint), the memory
(RSS of this process and of the child that simulates) step by step, and optionally the wall
time of ``bitesim demo``.

Each step is a real Drake trial: render the observation (a kept station with the camera,
the step's piece loaded), the context function, the policy's decide + update, the oracle,
the trial's kept station with the piece loaded + plan (``plan``), the simulation, the
atomic checkpoint. ``--items 50 --attempts 10`` is the 500-step memory run.

    .venv/bin/python bench/bench_online.py [--items 3] [--attempts 4] [--context auto]
                                           [--cpu] [--demo] [--in-process]
                                           [--trials-per-child N] [--spare-lead N]
                                           [--observe-ahead N]
                                           (prints a Markdown snippet)

As ``bitesim online`` does, the renders and trials run in a child process of their own
(``manipulation.sim_process.SimulationProcess``); ``--in-process`` runs them here, as the
loop did before. ``--spare-lead N`` starts each replacement child N trials before it is due
(the default, ``SPARE_LEAD_TRIALS``, as ``bitesim online``); 0 starts it at the swap, as
before 2026-12-18's third session. The spare uses the core the waiting loop leaves idle,
so compare the two unpinned, one after the other. ``--observe-ahead N`` renders the
observations and their contexts in a second child, N steps ahead, as ``bitesim online``
does by default (here the default is 0, one child, as the earlier runs measured); the
render stage is then what a step waited for its observation.

``--cpu`` (for a machine busy with other work): every stage time is process CPU time
instead of wall time (``time.perf_counter`` is replaced by ``time.process_time`` in this
process, so also inside ``run_trial``'s own stage timers, but only with ``--in-process``:
the child's timers stay wall clocks); the steps-per-minute line then
gives both the wall rate and the CPU rate, which is what an idle core would do for
single-threaded stages (torch's context extraction may use 2 threads: its CPU time can
exceed its wall time).

The oracle's table is the shipped dataset's if it exists, else a flat placeholder table
(the oracle's answers do not change the cost of a step).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine_info import describe

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("DRAKE_ALLOW_NETWORK", "meshcat")


def episode(args, tmp: Path):
    from learning import online
    from learning.experts import OracleExpert, load_success_table
    from learning.online_run import OnlineOptions, load_context, load_pretraining
    from manipulation.errors import BitesimError
    from manipulation.foods import food_names
    from manipulation.primitives import ACTIONS

    ns = OnlineOptions(context=args.context)
    try:
        table = load_success_table()
        table_note = table.source
    except BitesimError:
        flat = tmp / "flat.json"
        flat.write_text(json.dumps({f: dict.fromkeys(ACTIONS, 0.5) for f in food_names()}))
        table, table_note = load_success_table(flat), "flat placeholder (no shipped dataset)"
    context = load_context(ns)
    pretraining, pre_note = load_pretraining(ns, context)
    foods = table.validation_foods() or table.foods
    config = online.OnlineConfig(
        foods=tuple(f for f in foods if f in food_names()),
        items=args.items,
        attempts=args.attempts,
        seed=args.seed,
        pretrain="TA_or_TV" if pretraining is not None else "none",
    )
    from manipulation.sim_process import LocalSimulator, SimulationProcess, rss_mb

    # As ``bitesim online`` does: Drake in a child process unless --in-process.
    observer = None
    if args.in_process:
        simulator = LocalSimulator()
    else:
        simulator = SimulationProcess(
            trials_per_child=args.trials_per_child, spare_lead_trials=args.spare_lead
        )
        if args.observe_ahead or args.speculate:  # as ``bitesim online --observe-ahead N``
            observer = SimulationProcess(
                trials_per_child=args.trials_per_child, spare_lead_trials=args.spare_lead,
                counts="trials" if args.speculate else "observations",
            )  # fmt: skip
    with simulator as sim, observer or contextlib.nullcontext() as obs:
        ep = online.OnlineEpisode(
            config, context, OracleExpert(table), tmp / "ep", table=table,
            pretraining=pretraining, progress=lambda line: print(line, file=sys.stderr),
            simulator=sim, observer=obs, observe_ahead=max(args.observe_ahead, 1),
            speculate=args.speculate,
        )  # fmt: skip
        t0 = time.monotonic()
        ep.start()
        ep.prepare()  # as ``bitesim online`` does: every station the episode needs, built first
        t_setup = time.monotonic() - t0
        t0, c0 = time.monotonic(), time.process_time()

        def sample() -> tuple[float, float, float]:
            """(this process, the simulating child or 0, the observing child or 0), read
            from /proc: asking a child would wait for the work it has queued (a speculative
            trial) and so change what is measured."""
            return (
                rss_mb(),
                0.0 if args.in_process else rss_mb(sim.pid),
                0.0 if obs is None else rss_mb(obs.pid),
            )

        rss, kept = [sample()], [sim.kept_stations()]
        args.spare_mb = 0.0
        while not ep.finished:
            ep.progress(ep.progress_line(ep.step()))
            rss.append(sample())
            kept.append(kept[-1])  # asked of the child once more at the end (see sample)
            spare = getattr(sim, "spare_pid", None)  # the replacement getting ready, if any
            args.spare_mb = max(args.spare_mb, rss_mb(spare) if spare else 0.0)
        wall, cpu = time.monotonic() - t0, time.process_time() - c0
        kept[-1] = sim.kept_stations()
        args.children = getattr(sim, "children_started", 0)
        args.observers = getattr(obs, "children_started", 0)
    return ep, wall, cpu, t_setup, context.name, pre_note, table_note, (rss, kept)


def memory_lines(rss: list[tuple[float, float]], kept: list[int]) -> list[str]:
    """RSS after setup (the episode's stations are built then), after the first 10 steps
    (torch's kernels loaded), at the end; the growth over the episode and after step 10. The
    total is this process plus the simulating child (0 with --in-process) plus the observing
    child (0 without --observe-ahead), each row given."""
    total = [sum(r) for r in rss]
    n = len(total) - 1
    warm = total[min(10, n)]
    lines = [f"RSS (this process + the child processes): {total[0]:.0f} MB after setup, "
             f"{warm:.0f} MB after step {min(10, n)}, {total[-1]:.0f} MB after step {n}; "
             f"growth over the {n} steps: **{total[-1] - total[0]:+.0f} MB**; after step 10: "
             f"{total[-1] - warm:+.0f} MB ({(total[-1] - warm) / max(n - 10, 1):+.3f} MB/step); "
             f"peak {max(total):.0f} MB ({max(total) - total[0]:+.0f} MB over setup)."]  # fmt: skip
    marks = sorted({min(k, n) for k in (0, 10, 50, 100, 200, 300, 400, n)})
    lines.append("\n| after step | " + " | ".join(str(k) for k in marks) + " |")
    lines.append("|---" * (len(marks) + 1) + "|")
    lines.append("| RSS MB, total | " + " | ".join(f"{total[k]:.0f}" for k in marks) + " |")
    lines.append("| this process | " + " | ".join(f"{rss[k][0]:.0f}" for k in marks) + " |")
    lines.append("| the child | " + " | ".join(f"{rss[k][1]:.0f}" for k in marks) + " |")
    if any(r[2] for r in rss):
        lines.append(
            "| the observing child | " + " | ".join(f"{rss[k][2]:.0f}" for k in marks) + " |"
        )
    lines.append(
        f"\nKept stations in the simulating child: {kept[0]} after setup, {kept[-1]} at the end."
    )
    return lines


def main() -> None:
    from manipulation.sim_process import SPARE_LEAD_TRIALS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--items", type=int, default=3)
    ap.add_argument("--attempts", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--context", choices=("auto", "network", "pixels"), default="auto")
    ap.add_argument("--demo", action="store_true", help="also time `bitesim demo`")
    ap.add_argument("--cpu", action="store_true", help="stage times as process CPU time")
    ap.add_argument(
        "--in-process",
        action="store_true",
        help="render and simulate in this process (bitesim online --in-process)",
    )
    ap.add_argument(
        "--trials-per-child",
        type=int,
        default=None,
        metavar="N",
        help="replace the simulating child after N trials (bitesim online's option)",
    )
    ap.add_argument(
        "--spare-lead",
        type=int,
        default=SPARE_LEAD_TRIALS,
        metavar="N",
        help="start each replacement child N trials before it is due (0: at the swap)",
    )
    ap.add_argument(
        "--observe-ahead",
        type=int,
        default=0,
        metavar="N",
        help="render the observations in a second child, N steps ahead (bitesim online's "
        "option; default here 0: one child, so that earlier runs compare)",
    )
    ap.add_argument(
        "--speculate",
        action="store_true",
        help="run the next step's likely trial in a second child (bitesim online's option)",
    )
    args = ap.parse_args()
    if args.speculate and args.in_process:
        ap.error("--speculate needs the child processes (not --in-process)")
    if args.observe_ahead and args.in_process:
        ap.error("--observe-ahead needs the child processes (not --in-process)")
    if args.cpu:
        time.perf_counter = time.process_time  # every stage timer of this process
    with tempfile.TemporaryDirectory() as tmp:
        ep, wall, cpu, setup, ctx, pre, table, memory = episode(args, Path(tmp))
        demo_s = None
        if args.demo:
            t0 = time.monotonic()
            subprocess.run(
                [sys.executable, "-m", "learning.cli", "demo", "--out", str(Path(tmp) / "demo")],
                cwd=ROOT,
                check=True,
                stdout=subprocess.DEVNULL,
            )
            demo_s = time.monotonic() - t0
    from learning.online import STAGES

    steps = ep.steps
    n = len(steps)
    print(f"## Online loop (`bitesim online`)\n\nMachine: {describe(('drake', 'torch'))}.\n")
    print(
        f"Episode: {ep.config.describe()}; contexts: {ctx}; {pre}; oracle table: {table}. "
        f"Setup (policy build + pretraining) {setup:.2f} s.\n"
    )
    print(f"**{n} steps in {wall:.1f} s wall: {60 * n / wall:.1f} steps per minute** "
          f"({wall / n:.2f} s per step); process CPU {cpu:.1f} s: "
          f"{60 * n / cpu:.1f} steps per CPU minute ({cpu / n:.2f} CPU s per step).\n")  # fmt: skip
    unit = "CPU s" if args.cpu else "s"
    print(f"| stage | median {unit} / step | mean {unit} / step | share |\n|---|---|---|---|")
    total = sum(sum(s.wall.values()) for s in steps)
    for k in STAGES:
        vals = [s.wall.get(k, 0.0) for s in steps]
        share = sum(vals) / total if total else 0.0
        print(
            f"| {k} | {statistics.median(vals):.4f} | {statistics.mean(vals):.4f} | {share:.1%} |"
        )
    if not args.cpu:
        other = wall - total
        print(f"| other (progress, logging) | | {other / n:.4f} | {other / wall:.1%} of wall |")
    print(
        "\nrender = a station with the wrist camera + one RGB-D render; plan = run_trial's "
        "station build + planning; simulate = the Drake simulation of entry, dwell, lift and "
        "hold; decide = the policy's decide + update; checkpoint = the atomic .npz write."
    )
    if ep.speculate:
        hits, misses = ep.speculation["hits"], ep.speculation["misses"]
        print(
            f"\nSpeculative trials: {hits} of {hits + misses} guessed the step's action. A "
            "guessed step's plan and simulate times are the child's, mostly spent during "
            "the step before: the stages add up to more than the wall time."
        )
    print("\n" + "\n".join(memory_lines(*memory)))
    if not args.in_process:
        print(
            f"\nSimulating children started: {args.children}, observing ones: "
            f"{args.observers} (trials per child: "
            f"{args.trials_per_child or 'all'}; each replacement started "
            f"{args.spare_lead} trials ahead). The slowest render stages (a replacement is "
            "waited for there): "
            + ", ".join(f"{v:.2f}" for v in sorted(s.wall.get("render", 0.0) for s in steps)[-4:])
            + " s. The spare child, while it got ready beside the working one, held up to "
            f"{args.spare_mb:.0f} MB (not in the table above)."
        )
    if demo_s is not None:
        print(f"\n`bitesim demo` (no arguments) wall time: **{demo_s:.0f} s**.")


if __name__ == "__main__":
    main()
