"""Judge a physics change without regenerating the dataset: paired re-simulation.

Re-runs the first ``--k`` trials of every selected (food, scene, action) cell of a dataset
(default: the shipped one) with the code on ``sys.path`` (run it from the root of the
tree whose code you want to test), on the same seeds, and prints which labels changed.
It then projects the calibration: each pooled cell's rate is the stored rate plus the
cell's mean label change on the re-simulated trials, compared with the real robot by
``learning.calibration.compare_to_reference``. Paired seeds make the change's effect far
less noisy than comparing two independent runs; the projected pooled Spearman and MAE come
with a 95% interval from redrawing each cell's re-simulated trials
(``learning.paired_projection``): at small ``--k`` it says whether the change is told apart
from the stored fit at all. 360 trials (10 calibration foods x 6
actions x 3 scenes x 2) take ~3.5 min on 2 cores.

Run: ``.venv/bin/python bench/resimulate_shipped.py [--foods apple banana] [--actions TV-0]
[--k 2] [--workers 2] [--dataset DIR] [--primitives FILE] [--skewer FILE] [--scenes wall]
[--position-sigma-mm 1] [--out changed.parquet]``.
``--position-sigma-mm``: plan from a food pose whose error in the plane has that size (the
shipped 2 mm is a judgement, "a wrist RGB-D camera at ~15 cm"); every trial draws the same
four normals from its seed, so the error's direction is paired and only its size changes.
``--scenes``: for a change that touches only those scenes (the wall's placement, the rim's
shape), every trial of them is re-simulated (``--k 10``) and the rest keep their stored
labels; the calibration printed is then the regeneration's exactly, with its scene effects,
at a third of the trials.
``--primitives``: run each action by that name from FILE (the form of
manipulation/primitives.yaml) instead of the shipped primitives, to judge a change of an
action's geometry the same way; the file must define every selected action. A file that
changes an action's roll is warned about: the foods without a major axis then run at another
fork yaw, and their labels are redrawn rather than paired. Ctrl-C (or a worker that dies)
keeps the trials re-simulated so far in ``--out``, with one line saying how many.
``--skewer``: run the skewer model with the settings of FILE (manipulation/skewer_file.py:
e.g. the edge split read at every level, or the converged entry point), the readings the
team has not chosen between, without patching the code.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
sys.path.insert(0, os.getcwd())  # the code under test, ahead of the editable install

CALIBRATION_FOODS = (
    "apple banana cantaloupe carrot cauliflower cherry_tomato grape lettuce spinach strawberry"
).split()


def projected_calibration(stored, chosen, new_success, new_reason):
    """The calibration if each pooled cell's stored rate moved by the mean label change of its
    re-simulated trials (``chosen``: rows of ``stored``; ``new_success``, ``new_reason``: their
    new labels and reasons), over the trials the real protocol records in both runs."""
    import numpy as np

    from learning.calibration import compare_to_reference
    from learning.paired_projection import RATE_DECIMALS, paired_pairs
    from learning.report import calibration_table

    pairs = paired_pairs(chosen, new_success, new_reason)
    both = pairs.dropna(subset=["old", "new"])
    delta = both.assign(change=both.new - both.old).groupby(["food", "action"]).change.mean()
    table = calibration_table(stored)
    for i in table.index[table.scene == "pooled"]:
        key = (table.at[i, "food"], table.at[i, "action"])
        moved = table.at[i, "rate"] + (float(delta[key]) if key in delta.index else 0.0)
        # Every pooled rate rounded alike (learning.paired_projection): float residue must
        # not break a tie.
        table.at[i, "rate"] = float(np.clip(round(moved, RATE_DECIMALS), 0.0, 1.0))
    return compare_to_reference(table)


def exact_calibration(stored, chosen, new_success, new_reason):
    """The calibration of the stored dataset with ``chosen``'s trials relabelled (their new
    labels and reasons, in ``chosen``'s order) and every other trial as stored: the
    regeneration's, when the change touches only the trials re-simulated (``--scenes`` with
    every trial of those scenes)."""
    from learning.calibration import compare_to_reference
    from learning.report import calibration_table

    relabelled = stored.set_index("trial_id")
    ids = list(chosen["trial_id"])
    relabelled.loc[ids, "success"] = list(new_success)
    relabelled.loc[ids, "reason"] = list(new_reason)
    return compare_to_reference(calibration_table(relabelled.reset_index()))


def check_whole_scenes(stored, k: int) -> None:
    """``--scenes`` projects exactly, so it needs every trial of each selected cell."""
    per_cell = int(stored["trial"].max()) + 1
    if k < per_cell:
        raise SystemExit(
            f"--scenes needs --k {per_cell} (every trial of the dataset's cells): the other "
            "scenes keep their stored labels, and only a run of every trial of the selected "
            "ones gives the regeneration's calibration exactly"
        )


def projection_interval(stored, chosen, new_success, new_reason):
    """The regeneration's pooled fit drawn from the same re-simulated trials, with its 95%
    interval (``learning.paired_projection``)."""
    from learning.calibration import compare_to_reference
    from learning.paired_projection import paired_pairs, paired_projection
    from learning.report import calibration_table

    cells = compare_to_reference(calibration_table(stored)).compared_pooled_cells
    return paired_projection(cells, paired_pairs(chosen, new_success, new_reason))


def unpaired_rolls(actions, primitive_file) -> list[str]:
    """Warnings for the actions whose roll the file changes: a rotation-free piece is then
    re-simulated with the fork at another yaw in the world, so its labels are redrawn rather
    than paired (swapping TA's rolls moved cantaloupe's TA 25 -> 18 of 30 by that alone;
    docs/benchmarks.md, "TA's row turned 90 degrees as well")."""
    from manipulation.primitives import get_primitive

    out = []
    for action in actions:
        new, old = get_primitive(action, primitive_file), get_primitive(action)
        if new.roll_deg != old.roll_deg:
            out.append(
                f"warning: {action}'s roll is {new.roll_deg:g} deg in {primitive_file} "
                f"({old.roll_deg:g} shipped): the foods without a major axis run at another "
                "fork yaw, so their labels are redrawn, not paired"
            )
    return out


def progress(results, total: int, desc: str):
    """``results`` (an iterator of finished trials) with a progress bar on stderr: count,
    rate and ETA."""
    from tqdm import tqdm

    return tqdm(results, total=total, desc=desc, unit="trial", file=sys.stderr, smoothing=0.1)


STORED_COLUMNS = ["trial_id", "food", "scene", "action", "seed", "trial", "success", "reason"]


def shipped_trials(dataset: Path, k: int, foods, actions=None, scenes=None):
    """(every stored trial, the first ``k`` trials of each selected cell) of ``dataset``."""
    import pandas as pd

    stored = pd.read_parquet(dataset / "trials.parquet", columns=STORED_COLUMNS)
    chosen = stored[(stored.trial < k) & stored.food.isin(foods)]
    if actions:
        chosen = chosen[chosen.action.isin(actions)]
    if scenes:
        chosen = chosen[chosen.scene.isin(scenes)]
    return stored, chosen.reset_index(drop=True)


def _label(job: tuple) -> tuple[str, bool, str]:
    from manipulation.execute import run_trial

    trial_id, scene, food, action, seed, primitive_file, skewer, noise = job
    record = run_trial(
        scene, food, action, int(seed), primitive_file=primitive_file, skewer=skewer, noise=noise
    )
    return trial_id, bool(record.success), record.reason


def resimulated(
    chosen, primitive_file, skewer, workers: int, desc: str = "re-simulating", noise=None
):
    """(trial id, success, reason) of each of ``chosen``'s trials run again on its stored
    seed (``primitive_file``, ``skewer``, ``noise``: what to run it with, the last a
    :class:`manipulation.primitives.PerceptionNoise`; None: the shipped), on the project's
    trial pool as they finish, with a progress bar."""
    from manipulation.parallel import trial_pool_map

    jobs = [
        (r.trial_id, r.scene, r.food, r.action, r.seed, primitive_file, skewer, noise)
        for r in chosen.itertuples()
    ]
    return progress(trial_pool_map(_label, jobs, workers), len(jobs), desc)


def with_new_labels(rows, again: dict):
    """``rows`` of the stored trials with their re-simulated labels (``again``: trial id ->
    (success, reason)) as the columns new_success and new_reason."""
    return rows.assign(
        new_success=[again[t][0] for t in rows.trial_id],
        new_reason=[again[t][1] for t in rows.trial_id],
    )


def keep_partial(chosen, again: dict, out: Path | None) -> None:
    """After Ctrl-C or a dead worker: the trials re-simulated so far go to ``out`` (with
    their new labels), and one line says how many; a partial run projects nothing."""
    print(f"\ninterrupted: {len(again)} of {len(chosen)} trials re-simulated", file=sys.stderr)
    if out is None or not again:
        return
    with_new_labels(chosen[chosen.trial_id.isin(again)], again).to_parquet(out)
    print(f"kept in {out} (no projection from a partial run)", file=sys.stderr)


def main() -> None:

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--foods", nargs="+", default=list(CALIBRATION_FOODS))
    ap.add_argument("--actions", nargs="+", default=None)
    ap.add_argument("--k", type=int, default=2, help="trials per (food, scene, action) cell")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dataset", type=Path, default=Path("data/dataset"))
    ap.add_argument("--out", type=Path, default=None, help="Parquet of old and new labels")
    ap.add_argument("--primitives", type=Path, default=None, help="a primitives file to run")
    ap.add_argument(
        "--skewer",
        type=Path,
        default=None,
        help="a skewer settings file to run (manipulation/skewer_file.py)",
    )
    ap.add_argument(
        "--position-sigma-mm",
        type=float,
        default=None,
        help="the planner's perception error in the plane, 1 sigma in mm (shipped: 2); its "
        "height (1 mm) and yaw (5 deg) errors stay, and each trial draws the same normals",
    )
    ap.add_argument(
        "--scenes",
        nargs="+",
        default=None,
        help="re-simulate only these scenes (for a change that touches no other; needs --k 10): "
        "the calibration is then the regeneration's, exactly, with the other scenes as stored",
    )
    args = ap.parse_args()
    stored, chosen = shipped_trials(args.dataset, args.k, args.foods, args.actions, args.scenes)
    if args.scenes:
        check_whole_scenes(stored, args.k)
    if args.primitives is not None:
        # Loads every selected action from the file first: fails early, naming what is missing.
        for line in unpaired_rolls(sorted(set(chosen.action)), args.primitives):
            print(line, file=sys.stderr)
    primitive_file = str(args.primitives) if args.primitives is not None else None
    skewer = None
    if args.skewer is not None:
        from manipulation.skewer_file import load_skewer_config, skewer_changes

        skewer = load_skewer_config(args.skewer)  # fails early, naming what is wrong
        print(f"skewer settings changed: {skewer_changes(skewer)}", file=sys.stderr)
    noise = None
    if args.position_sigma_mm is not None:
        from manipulation.primitives import PerceptionNoise

        noise = PerceptionNoise(position_sigma_m=args.position_sigma_mm / 1000.0)  # checked
        print(f"perception position sigma: {args.position_sigma_mm:g} mm", file=sys.stderr)
    tic = time.perf_counter()
    # The project's own trial pool: the workers are started as the dataset's are.
    from manipulation.errors import BitesimError

    done = resimulated(chosen, primitive_file, skewer, args.workers, noise=noise)
    again: dict = {}
    try:
        for tid, ok, reason in done:
            again[tid] = (ok, reason)
    except KeyboardInterrupt:
        keep_partial(chosen, again, args.out)
        sys.exit(130)
    except BitesimError as err:  # a worker died: say so, keep what finished
        print(f"error: {err}", file=sys.stderr)
        keep_partial(chosen, again, args.out)
        sys.exit(1)
    print(f"{len(chosen)} trials re-simulated in {time.perf_counter() - tic:.0f} s")
    chosen = with_new_labels(chosen, again)
    if args.out is not None:
        chosen.to_parquet(args.out)
    cells = chosen.groupby(["food", "action"]).agg(
        n=("success", "size"), old=("success", "sum"), new=("new_success", "sum")
    )
    cells["delta"] = (cells.new - cells.old) / cells.n
    changed = int((chosen.success != chosen.new_success).sum())
    print(cells[cells.delta != 0].to_string() if changed else "no label changed")
    print(f"changed labels: {changed} of {len(chosen)}\n")
    if args.scenes:
        from learning.scene_effects import scene_effects_of

        exact = exact_calibration(stored, chosen, chosen.new_success, chosen.new_reason)
        print(f"the regeneration's calibration (scenes {', '.join(args.scenes)} re-simulated, "
              "every other trial as stored):")  # fmt: skip
        print("\n".join(exact.summary_lines()))
        for effect in scene_effects_of(exact.cells):
            print("  " + effect.line())
        return
    print("projected (pooled cells only; per-scene cells are the stored ones):")
    projected = projected_calibration(stored, chosen, chosen.new_success, chosen.new_reason)
    print("\n".join(projected.summary_lines()))
    print("  " + projected.pooled_spearman_spread().line() + " (of the projected table)")
    interval = projection_interval(stored, chosen, chosen.new_success, chosen.new_reason)
    print("\n".join("  " + line for line in interval.lines()))


if __name__ == "__main__":
    main()
