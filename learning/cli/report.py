"""``bitesim report``: success-rate report of a trial dataset, compared with the real robot.

Success rate per food x action (pooled and per scene, with counts and Wilson 95% intervals),
the best action per food, the D_p/D_v split, failure reasons, and the comparison with the
real-robot success rates (Spearman, MAE, best pitch, the calibration targets; or, with
--reference FILE, against another real-robot table, e.g. foods held out of the
calibration, with the targets unchecked). Writes CSV, Markdown and heatmaps.
"""

from __future__ import annotations

import argparse

from learning.cli import options
from manipulation.errors import BitesimError


def add_arguments(p: argparse.ArgumentParser) -> None:
    options.add_path(p, "--dataset", None, "dataset directory (default: the shipped "
                     "data/dataset of the repository)")  # fmt: skip
    options.add_path(p, "--out", "out/report", "output directory")
    options.add_path(p, "--json", None, "write {food: {action: rate}}", "FILE")
    options.add_flag(p, "--no-verify", "skip the check of the row count and image shards "
                     "against the manifest")  # fmt: skip
    options.add_path(p, "--reference", None, "compare with this real-robot table instead of "
                     "the shipped one (the columns of models/reference/real_robot_success.csv: "
                     "food, scene, action, rate, trials, with the scene 'pooled' rows); the "
                     "calibration targets are then not checked", "FILE")  # fmt: skip
    options.add_flag(p, "--all-trials", "compare every trial with the real robot, also those "
                     "its data collection would not have recorded (no plan; no tine "
                     "touched)")  # fmt: skip
    p.set_defaults(func=run, output_dirs=("out",), output_files=("json",))


def run(args: argparse.Namespace) -> int:
    from learning import report
    from manipulation.dataset.store import MANIFEST_FILE, load_dataset

    if args.dataset is None:
        path = report.SHIPPED_DATASET
        if not (path / MANIFEST_FILE).is_file():
            raise BitesimError(
                f"no shipped dataset at {path}: make it with `bitesim dataset --out "
                "data/dataset` at the repository root, or pass --dataset DIR"
            )
    else:
        path = args.dataset
        if not path.is_dir():
            raise BitesimError(f"--dataset {path}: no such directory")
    dataset = load_dataset(path)
    if not args.no_verify:
        dataset.verify()  # row count and image shards against the manifest
    reference, source = None, None
    if args.reference is not None:
        reference, source = _reference(args.reference), str(args.reference)
    result = report.build_report(
        dataset, reference, recorded_only=not args.all_trials, reference_source=source
    )
    files = report.write_report(result, args.out)
    if args.json is not None:
        files.append(report.write_json(result, args.json))
    print(report.summary_text(result))
    print("\nwritten: " + ", ".join(str(f) for f in files))
    return 0


def _reference(path):
    """The real-robot table at ``path``, validated; it must have pooled rows."""
    from learning.calibration import POOLED, load_reference

    table = load_reference(path)
    if not (table["scene"] == POOLED).any():
        raise BitesimError(
            f"--reference {path}: no rows of scene {POOLED!r}; the comparison reads the "
            "pooled cells (each food and action over the scenes)"
        )
    return table
