"""The paper comparison's wall times (issue: the paper's result reproduced): `bitesim
experiment` on the shipped defaults, the same experiment in the reference (primal)
representation and on the settings' grids as given (no extension) in the same run, and the
whole `bitesim paper`, with its experiments in process on the grids as given and extended.

    .venv/bin/python bench/bench_paper.py [--workers N] [--skip-paper]

(record the results in docs/benchmarks.md)
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from machine_info import describe

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def cli_seconds(args: list[str]) -> float:
    """Wall seconds of one `bitesim` command in a fresh process (imports included)."""
    t = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "learning.cli", *args],
        check=True,
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - t


def in_process(representation: str, workers: int, **grid) -> tuple[float, object]:
    """(seconds of run_experiment, its result) on the shipped contexts."""
    from learning import bandit_data, experiment, shipped

    data = bandit_data.load_trials(shipped.TRIALS, shipped.CONTEXTS)
    config = replace(experiment.ExperimentConfig(), representation=representation, **grid)
    t = time.perf_counter()
    result = experiment.run_experiment(data, config, workers=workers)
    return time.perf_counter() - t, result


def paper_in_process(workers: int, setting_extensions: int) -> float:
    """Seconds of every dataset's experiment of `bitesim paper` (no report written)."""
    from learning import experiment, paper

    grid = replace(experiment.ExperimentConfig(), setting_extensions=setting_extensions)
    t = time.perf_counter()
    paper.run_paper(paper.PaperConfig(experiment=grid, workers=workers), say=lambda *a: None)
    return time.perf_counter() - t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--skip-paper", action="store_true")
    args = ap.parse_args()
    from learning import shipped

    shipped.ensure_bandit_data()  # built once; not part of any timing below
    print(f"Machine: {describe(('numpy',))}; {args.workers} workers.", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        wall = cli_seconds(["experiment", "--workers", str(args.workers), "--out", str(out / "e")])
        print(f"bitesim experiment (shipped defaults, CLI wall): {wall:.1f} s", flush=True)
        dual, result_d = in_process("dual", args.workers)
        primal, result_p = in_process("primal", args.workers)
        print(
            f"run_experiment, dual (default): {dual:.1f} s; primal (reference): {primal:.1f} s; "
            f"speed-up {primal / dual:.2f}x; tuned alpha {result_d.alpha:g} / "
            f"{result_p.alpha:g}",
            flush=True,
        )
        given, result_g = in_process("dual", args.workers, setting_extensions=0)
        added = len(result_d.episodes) - len(result_g.episodes)
        print(
            f"run_experiment, the settings' grids as given (setting_extensions=0): {given:.1f} "
            f"s; extended (default): {dual:.1f} s, {added} more episode rows "
            f"({len(result_d.episodes)} against {len(result_g.episodes)})",
            flush=True,
        )
        if not args.skip_paper:
            paper = cli_seconds(["paper", "--workers", str(args.workers), "--out",
                                 str(out / "p"), "--doc", str(out / "p.md")])  # fmt: skip
            print(f"bitesim paper (5 real-table seeds + shipped, CLI wall): {paper:.1f} s")
            as_given = paper_in_process(args.workers, 0)
            extended = paper_in_process(args.workers, 3)
            print(
                f"bitesim paper's experiments in process: grids as given {as_given:.1f} s, "
                f"extended (default) {extended:.1f} s",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
