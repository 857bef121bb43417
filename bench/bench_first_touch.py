"""What carries a tine's force on the step it first touches the food: indentation or dissipation.

SAP's compliant contact pushes with k (penetration + tau * penetration rate), tau the pair's
relaxation time (Drake sums the two geometries' values; one that declares none counts 0.1 s).
This script re-runs one shipped trial per (food, action) in the isolated scene and, for every
tine, compares on the step it first touches the food:

- the total force of its hydroelastic contact on the food (``F_Ac_W``: pressure, dissipation
  and friction), which the puncture test reads;
- the elastic part alone, the pressure field integrated over the contact surface
  (sum over faces of e * area * normal), i.e. what the indentation alone would push with;
- their ratio as ``non_elastic_share`` = 1 - elastic / total: the dissipation term plus the
  friction it carries;
- the puncture threshold F_p = sigma_p * A_tip, and how many steps after the first touch the
  tine pierced (0: on the first touching step itself).

Run from the root of the tree under test (its code goes first on sys.path), e.g.
``.venv/bin/python bench/bench_first_touch.py [--foods cantaloupe grape] [--actions VS-0 TA-0]
[--trial 0] [--out first_touch.csv]``. One core; ~2 s per trial.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
sys.path.insert(0, os.getcwd())  # the code under test, ahead of the editable install


class FirstTouchProbe:
    """Wraps ``SkewerModel.tine_forces_on_food`` to log each tine's first touching step."""

    def __init__(self):
        from manipulation import skewer

        self.skewer = skewer
        self.original = skewer.SkewerModel.tine_forces_on_food
        self.rows: dict[int, dict] = {}
        self.model = None

    def __enter__(self):
        probe = self

        def logged(model, plant_context):
            forces = probe.original(model, plant_context)
            probe.model = model
            probe.record(model, plant_context, forces)
            return forces

        self.skewer.SkewerModel.tine_forces_on_food = logged
        return self

    def __exit__(self, *exc):
        self.skewer.SkewerModel.tine_forces_on_food = self.original

    def record(self, model, plant_context, forces) -> None:
        for k, f in enumerate(forces):
            if k not in self.rows and np.linalg.norm(f) > model.config.touch_force_n:
                self.rows[k] = {"t_touch": plant_context.get_time(),
                                "total_n": float(np.linalg.norm(f)),
                                "elastic_n": self._elastic(model, plant_context, k)}  # fmt: skip

    @staticmethod
    def _elastic(model, plant_context, k: int) -> float:
        from manipulation.skewer import elastic_force_on_M

        results = model.plant.get_contact_results_output_port().Eval(plant_context)
        food = model.food_geometry_id
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            other = surface.id_N() if surface.id_M() == food else surface.id_M()
            if food in (surface.id_M(), surface.id_N()) and model._tine_of_geometry.get(other) == k:
                return float(np.linalg.norm(elastic_force_on_M(surface)))
        return 0.0


def probe_trial(scene: str, food: str, action: str, seed: int) -> list[dict]:
    """One row per tine that touched the food in the trial."""
    from manipulation.execute import run_trial

    with FirstTouchProbe() as probe:
        record = run_trial(scene, food, action, seed)
    model = probe.model
    if model is None:
        return []
    dt = model.time_step
    rows = []
    for k, row in sorted(probe.rows.items()):
        tine = model.tines[k]
        steps = None if tine.t_puncture is None else round((tine.t_puncture - row["t_touch"]) / dt)
        rows.append({
            "food": food, "action": action, "seed": seed, "tine": k, **row,
            "non_elastic_share": 1.0 - row["elastic_n"] / row["total_n"],
            "puncture_force_n": model.mechanics.puncture_force_n,
            "steps_to_puncture": steps, "reason": record.reason,
        })  # fmt: skip
    return rows


def main() -> None:
    import pandas as pd
    from machine_info import describe
    from resimulate_shipped import shipped_trials

    from manipulation.foods import food_names

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--foods", nargs="+", default=None, help="default: all 16")
    ap.add_argument("--actions", nargs="+", default=["VS-0", "TA-0"])
    ap.add_argument("--trial", type=int, default=0, help="which shipped trial of each cell")
    ap.add_argument("--dataset", type=Path, default=Path("data/dataset"))
    ap.add_argument("--out", type=Path, default=None, help="CSV of every tine's row")
    args = ap.parse_args()
    foods = args.foods or food_names()
    _, chosen = shipped_trials(args.dataset, args.trial + 1, foods, args.actions, ["isolated"])
    chosen = chosen[chosen.trial == args.trial]
    rows = []
    for r in chosen.itertuples():
        rows.extend(probe_trial(r.scene, r.food, r.action, int(r.seed)))
        print(f"  {r.food} {r.action}: done", file=sys.stderr, flush=True)
    table = pd.DataFrame(rows)
    if args.out is not None:
        table.to_csv(args.out, index=False)
    summary = table.groupby(["food", "action"]).agg(
        tines=("tine", "size"),
        total_n=("total_n", "median"),
        elastic_n=("elastic_n", "median"),
        non_elastic_share=("non_elastic_share", "median"),
        puncture_force_n=("puncture_force_n", "first"),
        pierced_on_first_step=("steps_to_puncture", lambda s: int((s == 0).sum())),
        reason=("reason", "first"),
    )
    print(describe())
    cols = ["food", "action", *summary.columns]
    print("| " + " | ".join(cols) + " |\n|" + "---|" * len(cols))
    for (food, action), row in summary.round(3).iterrows():
        print("| " + " | ".join([food, action, *(str(v) for v in row)]) + " |")


if __name__ == "__main__":
    main()
