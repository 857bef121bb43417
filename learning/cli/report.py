"""``bitesim report``: success rates of a dataset, best actions, split, calibration."""

from __future__ import annotations

import argparse
from pathlib import Path

from manipulation.errors import BitesimError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="success-rate report of a trial dataset, compared with the real robot",
        description="Success rate per food x action (pooled and per scene, with counts and "
        "Wilson 95% intervals), the best action per food, the D_p/D_v split, failure "
        "reasons, and the comparison with the real-robot success rates (Spearman, MAE, best "
        "pitch, the calibration targets). Writes CSV, Markdown and heatmaps.",
    )
    p.add_argument(
        "--dataset",
        type=Path,
        default=None,
        metavar="DIR",
        help="dataset directory (default: the shipped data/dataset of the repository)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/report"),
        metavar="DIR",
        help="output directory (default out/report)",
    )
    p.add_argument(
        "--json", type=Path, default=None, metavar="FILE", help="write {food: {action: rate}}"
    )
    p.add_argument(
        "--no-verify",
        action="store_true",
        help="skip the check of the row count and image shards against the manifest",
    )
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
    result = report.build_report(dataset)
    files = report.write_report(result, args.out)
    if args.json is not None:
        files.append(report.write_json(result, args.json))
    print(report.summary_text(result))
    print("\nwritten: " + ", ".join(str(f) for f in files))
    return 0
