"""``bitesim foods``: print the food catalogue.

Print the food catalogue (models/foods.yaml): shape, sizes, nominal mass, stiffness,
friction and strengths of every food. Ranges are shown as lo-hi.
"""

from __future__ import annotations

import argparse
import json

FORMATS = ("table", "markdown", "csv", "json")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--format", choices=FORMATS, default="table", help="output format")
    p.add_argument("--catalogue", default=None, help="a catalogue YAML file (default: shipped)")
    p.set_defaults(func=run)


def catalogue_rows(catalogue_path: str | None = None) -> list[dict]:
    """One row per food: ranges as strings, the nominal piece's mass."""
    from manipulation.foods import load_catalogue, nominal_food

    def rng(pair, scale=1.0, fmt="{:.3g}"):
        lo, hi = pair[0] * scale, pair[1] * scale
        return fmt.format(lo) if lo == hi else f"{fmt.format(lo)}-{fmt.format(hi)}"

    rows = []
    for spec in load_catalogue(catalogue_path).values():
        nominal = nominal_food(spec)
        rows.append(
            {
                "index": spec.index,
                "food": spec.name,
                "shape": spec.shape,
                "size_mm": " x ".join(
                    f"{k}={rng(v, 1000, '{:.1f}')}" for k, v in spec.size_m.items()
                ),
                "major_axis": "yes" if spec.has_major_axis else "no",
                "mass_g": round(1000 * nominal.mass_kg(), 1),
                "density_kg_m3": rng(spec.density_kg_m3),
                "modulus_kpa": rng(spec.hydroelastic_modulus_pa, 1e-3),
                "friction": rng(spec.friction, 1, "{:.2f}"),
                "puncture_kpa": rng(spec.puncture_strength_pa, 1e-3),
                "shear_kpa": rng(spec.shear_strength_pa, 1e-3),
                "tear_kpa": rng(spec.tear_strength_pa, 1e-3),
            }
        )
    return rows


def format_rows(rows: list[dict], fmt: str) -> str:
    """Render rows as an aligned table, Markdown, CSV or JSON."""
    if fmt == "json":
        return json.dumps(rows, indent=2)
    cols = list(rows[0])
    if fmt == "csv":
        import csv
        import io

        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        return buf.getvalue().rstrip("\n")
    cells = [[str(r[c]) for c in cols] for r in rows]
    if fmt == "markdown":
        lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
        return "\n".join(lines + ["| " + " | ".join(c) + " |" for c in cells])
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    line = "  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True))
    body = ["  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join([line, "-" * len(line), *body])


def run(args: argparse.Namespace) -> int:
    print(format_rows(catalogue_rows(args.catalogue), args.format))
    return 0
