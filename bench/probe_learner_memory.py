"""The online loop's learner side alone: its memory over an episode without Drake in it.

``bitesim online`` renders and simulates in a child process (manipulation/sim_process.py);
this runs the same episode (50 items x 10 attempts, LinUCB-QG, the shipped network's
contexts and pretraining data) with a stand-in simulator: six observations rendered once
in a child, outcomes from a seeded coin. What is left in this process is the context
function, the policy, the PNG writes and the checkpoint; the flags switch parts off, and it
prints this process's RSS after steps 0, 10, 50, ..., 500 (docs/benchmarks.md, "The online
loop's memory: Drake in a child process of its own").

    .venv/bin/python bench/probe_learner_memory.py [--no-save] [--no-features] [--trace]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from manipulation.sim_process import Observation, SimulationProcess, rss_mb  # noqa: E402

OBSERVED = [("isolated", "apple"), ("wall", "banana"), ("lettuce", "carrot"),
            ("isolated", "kiwi"), ("wall", "strawberry"), ("lettuce", "grape")]  # fmt: skip


class StandInSimulator:
    """The simulator's methods without Drake: stored observations, a seeded coin."""

    def __init__(self, observations):
        self.observations = observations
        self.rng = np.random.default_rng(0)

    def prepare(self, trials, render=True) -> int:
        return 0

    def observe(self, scene, food, seed):
        rgb, depth = self.observations[seed % len(self.observations)]
        return rgb.copy(), depth.copy()

    def use_context(self, context) -> None:
        self.context = context

    def observe_context(self, scene, food, seed):
        rgb, depth = self.observe(scene, food, seed)
        return Observation(rgb, self.context(rgb, depth, scene), 0.0, 0.0)

    def trial(self, scene, food, action, seed):
        return SimpleNamespace(success=bool(self.rng.random() < 0.6), reason="success",
                               wall_build_s=0.0, wall_plan_s=0.0, wall_sim_s=0.0,
                               peak_force_n=1.0)  # fmt: skip


class FixedContext:
    """A context function that returns one precomputed context (no network pass)."""

    def __init__(self, real, x):
        self.real, self.x = real, x
        self.dim, self.name = real.dim, real.name

    def fingerprint(self) -> str:
        return self.real.fingerprint()

    def __call__(self, rgb, depth, scene):
        return self.x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--items", type=int, default=50)
    ap.add_argument("--no-save", action="store_true", help="no checkpoint after each step")
    ap.add_argument("--no-features", action="store_true", help="one precomputed context")
    ap.add_argument("--trace", action="store_true",
                    help="Python allocations made after step 50 and alive at the end")  # fmt: skip
    args = ap.parse_args()
    with SimulationProcess() as sim:
        observations = [sim.observe(scene, food, seed)
                        for seed, (scene, food) in enumerate(OBSERVED)]  # fmt: skip
    from learning import online
    from learning.experts import OracleExpert, load_success_table
    from learning.online_run import OnlineOptions, load_context, load_pretraining

    table = load_success_table()
    options = OnlineOptions(context="network")
    context = load_context(options)
    pretraining, _ = load_pretraining(options, context)
    if args.no_features:
        rgb, depth = observations[0]
        context = FixedContext(context, context(rgb, depth, OBSERVED[0][0]))
    config = online.OnlineConfig(foods=tuple(table.validation_foods()), items=args.items,
                                 attempts=10, seed=0, pretrain="TA_or_TV")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        episode = online.OnlineEpisode(
            config, context, OracleExpert(table), Path(tmp) / "ep", table=table,
            pretraining=pretraining, progress=lambda line: None,
            simulator=StandInSimulator(observations),
        )  # fmt: skip
        if args.no_save:
            episode.save = lambda: None
        episode.start()
        if args.trace:
            tracemalloc.start(25)
        rss, snapshot, t0 = [rss_mb()], None, time.monotonic()
        while not episode.finished:
            episode.step()
            rss.append(rss_mb())
            if args.trace and len(episode.steps) == 50:
                snapshot = tracemalloc.take_snapshot()
        n = len(rss) - 1
        flags = " ".join(f"--{k.replace('_', '-')}" for k, v in vars(args).items() if v is True)
        print(f"{n} steps in {time.monotonic() - t0:.0f} s ({flags or 'everything on'}); RSS MB "
              + " ".join(f"{k}:{rss[k]:.0f}" for k in sorted({0, 10, 50, 100, 200, 300, 400, n}))
              + f"; after step 10: {rss[n] - rss[10]:+.1f} MB")  # fmt: skip
        if snapshot is not None:
            for stat in tracemalloc.take_snapshot().compare_to(snapshot, "traceback")[:5]:
                print(stat)
                print("   ", "\n    ".join(stat.traceback.format()[-4:]))


if __name__ == "__main__":
    main()
