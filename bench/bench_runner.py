"""Benchmark: the trial runner against a reference commit, paired, in alternating rounds.

Each round runs the same trial set (every food x the six actions, one scene, seed 0: 96
trials) once with this tree's code and once with the reference commit's (checked out into a
temporary git worktree and imported from there), each in a fresh process pinned to one
core, so both see the same machine; each process is started as that tree starts its
trial processes (this tree's on jemalloc where the machine has it). It reports per way and
round the median full trial (setup + plan + simulate) and its stages, the planner's own
time, and checks that the two ways give the same records bit for bit (all but wall-clock
fields).

    .venv/bin/python bench/bench_runner.py [--reference 4818477] [--rounds 3] [--core 0]
                                           [--scene isolated] [--seeds 1]

Prints a Markdown snippet for docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from machine_info import describe

ROOT = Path(__file__).resolve().parents[1]
ACTIONS = ["VS-0", "VS-90", "TV-0", "TV-90", "TA-0", "TA-90"]


def worker(scene: str, seeds: int, out: Path) -> None:
    """Run the trial set with whatever ``manipulation`` is on the path; write JSON lines."""
    os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
    from manipulation.execute import run_trial
    from manipulation.foods import food_names

    run_trial(scene, "carrot", "VS-90", 0)  # imports, SNOPT start-up, the first station
    with out.open("w") as f:
        for food in food_names():
            for action in ACTIONS:
                for seed in range(seeds):
                    f.write(json.dumps(run_trial(scene, food, action, seed).as_dict()) + "\n")


def comparable(record: dict) -> dict:
    """A record without its wall-clock fields (the trial's and the planner's)."""
    from manipulation.dataset.store import strip_wall_clock

    return strip_wall_clock(record)


def trial_env(code: Path, env: dict) -> dict:
    """The environment the tree ``code`` starts its trial processes with (its allocator,
    manipulation/allocator.py); nothing for a tree without that module (asked there, the
    editable install would answer with this tree's)."""
    if not (code / "manipulation" / "allocator.py").is_file():
        return {}
    ask = (
        "import json; from manipulation.allocator import trial_process_env as f; "
        "print(json.dumps(f()))"
    )
    run = subprocess.run([sys.executable, "-c", ask], env=env, cwd=code, capture_output=True,
                         text=True, check=False)  # fmt: skip
    return json.loads(run.stdout) if run.returncode == 0 else {}


def run_way(code: Path, args, out: Path) -> list[dict]:
    """The trial set run by the tree ``code`` in a fresh process on one core, started as that
    tree starts its trial processes."""
    env = dict(os.environ, PYTHONPATH=str(code))
    env.update(trial_env(code, env))
    cmd = [
        "taskset",
        "-c",
        str(args.core),
        sys.executable,
        __file__,
        "--worker",
        str(out),
        "--scene",
        args.scene,
        "--seeds",
        str(args.seeds),
    ]
    subprocess.run(cmd, env=env, check=True, cwd=code, stderr=subprocess.DEVNULL)
    return [json.loads(line) for line in out.read_text().splitlines()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", default="4818477", help="git revision to compare with")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--core", type=int, default=0)
    ap.add_argument("--scene", default="isolated")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker is not None:
        worker(args.scene, args.seeds, args.worker)
        return
    from manipulation.dataset.store import WALL_CLOCK_COLUMNS as STAGES  # this tree's

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ref = tmp / "reference"
        subprocess.run(
            ["git", "worktree", "add", "--detach", "-q", str(ref), args.reference],
            cwd=ROOT,
            check=True,
        )
        try:
            rows, identical = [], []
            for r in range(1, args.rounds + 1):
                ways = {}
                for name, code in (("reference", ref), ("this tree", ROOT)):
                    ways[name] = run_way(code, args, tmp / f"{name}_{r}.jsonl")
                    recs = ways[name]
                    rows.append(
                        (
                            r,
                            name,
                            {k: statistics.median(x[k] for x in recs) for k in STAGES},
                            statistics.median(x["plan"].get("plan_time_s", 0.0) for x in recs),
                        )
                    )
                a, b = ways["reference"], ways["this tree"]
                identical.append(
                    sum(comparable(x) == comparable(y) for x, y in zip(a, b, strict=True))
                )
        finally:
            subprocess.run(
                ["git", "worktree", "remove", "--force", str(ref)], cwd=ROOT, check=False
            )
    n = len(a)
    print(
        f"Machine: {describe(('drake',))}; reference {args.reference}; scene {args.scene}, "
        f"{n} trials per way and round, one core (taskset -c {args.core}), rounds alternate.\n"
    )
    print(
        "| round | code | trial (median s) | setup (build/load) | plan stage | planner | "
        "simulate | AdvanceTo | skewer |\n|---|---|---|---|---|---|---|---|---|"
    )
    for r, name, m, planner in rows:
        print(
            f"| {r} | {name} | {m['wall_time_s']:.3f} | {m['wall_build_s']:.3f} | "
            f"{m['wall_plan_s']:.3f} | {1000 * planner:.1f} ms | {m['wall_sim_s']:.3f} | "
            f"{m['wall_advance_s']:.3f} | {m['wall_skewer_s']:.3f} |"
        )
    ratios = [
        rows[2 * i + 1][2]["wall_time_s"] / rows[2 * i][2]["wall_time_s"]
        for i in range(args.rounds)
    ]
    print(
        f"\nthis tree / reference, median trial per round: "
        f"{', '.join(f'{x:.3f}' for x in ratios)} (median {statistics.median(ratios):.3f}); "
        f"records identical (all but wall clocks): {', '.join(f'{k}/{n}' for k in identical)}."
    )


if __name__ == "__main__":
    main()
