"""Rewrite a copy of the tree so that a tine meets a food with the tissue's own dissipation.

The probe behind docs/benchmarks.md, "The tine's first touch". Drake sums a contact pair's
two relaxation times and gives a geometry that declares none 0.1 s, so today a wet food meets
the fork with 0.1 s (its own) + 0.1 s (the fork's default) = 0.2 s, and the plate alike. This
rewrites, in the tree at ROOT (a git worktree, never the working copy you commit from):

- the fork declares 0 s (steel: the pair's dissipation is the food's);
- a wet food declares 2 ms, tissue's viscous time at the tine's loading rate (tan(delta)
  ~0.1 over a ~10 ms rise), florets 0.402 s and leaves 0.902 s;
- the plate, its rim and the table declare 0.198 s, the lettuce bed 0.598 s.

Every food-support pair keeps the sum the settling study chose (0.2 / 0.6 / 1.1 s on the
plate, 0.6 / 1.0 / 1.5 s on the bed); only the fork's pairs change (a wet food's from
0.2 s to 2 ms). Then run ``bench/resimulate_shipped.py`` from ROOT.

Run: ``git worktree add /tmp/wt HEAD && .venv/bin/python bench/probe_tissue_relaxation.py
/tmp/wt``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

TISSUE_S = 0.002
SUPPORT_S = 0.2 - TISSUE_S  # the plate's share of the settling study's 0.2 s pair
RELAXATION = r"(relaxation_time_s: )([0-9.]+)"


def declare(urdf: Path, value: float) -> None:
    text = urdf.read_text()
    tag = f'<drake:rigid_hydroelastic/><drake:relaxation_time value="{value:g}"/>'
    urdf.write_text(text.replace("<drake:rigid_hydroelastic/>", tag))


def main(root: Path) -> None:
    declare(root / "models/fork/fork.urdf", 0.0)
    declare(root / "models/plate/plate.urdf", SUPPORT_S)
    declare(root / "models/table/table.urdf", SUPPORT_S)
    shift = 0.1 - TISSUE_S  # what each food hands to the support
    shift_relaxation(root / "models/foods.yaml", -shift)
    shift_relaxation(root / "scenes/lettuce.yaml", +shift)


def shift_relaxation(path: Path, delta: float) -> None:
    """Add ``delta`` to every ``relaxation_time_s`` value in the YAML file at ``path``."""

    def shifted(match: re.Match) -> str:
        return f"{match.group(1)}{float(match.group(2)) + delta:.3f}"

    path.write_text(re.sub(RELAXATION, shifted, path.read_text()))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: probe_tissue_relaxation.py ROOT (a git worktree of this repository)")
    main(Path(sys.argv[1]))
