"""Which simulated cells the calibration's fit hangs on.

A cell's leverage is how much the pooled Spearman of simulated against real rates would
change if that cell alone had its real rate, the others as simulated. It ranks where a
physics change would move the fit most, and it is how the fidelity work has chosen which
trials to trace (docs/calibration_notes.md). It is a diagnostic of the fit, never a target:
a cell brought to its real rate by a rule made for it is not calibration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from learning.calibration import require_columns, spearman
from manipulation.errors import BitesimError

LEVERAGE_SHOWN = 6  # cells `bitesim report` names


@dataclass(frozen=True)
class CellLeverage:
    """One pooled cell: its rates and what matching the real one alone would do."""

    food: str
    action: str
    sim_rate: float
    real_rate: float
    spearman_gain: float  # pooled Spearman with this cell at its real rate, minus the current
    mae_gain: float  # the same for the pooled MAE (<= 0: the MAE falls)


@dataclass(frozen=True)
class Leverage:
    """Every compared pooled cell's leverage, the largest Spearman gain first."""

    spearman: float  # the current pooled Spearman
    mae: float
    cells: tuple[CellLeverage, ...]

    def lines(self, shown: int = LEVERAGE_SHOWN) -> list[str]:
        head = (
            f"the cells the pooled Spearman hangs on (learning.fit_leverage): each alone at its "
            f"real rate would move it from {self.spearman:.3f} by"
        )
        body = [
            f"  {c.food} {c.action} (sim {c.sim_rate:.2f}, real {c.real_rate:.2f}): "
            f"{c.spearman_gain:+.3f} (MAE {c.mae_gain:+.3f})"
            for c in self.cells[:shown]
        ]
        return [head, *body]


def leverage_of(cells: pd.DataFrame) -> Leverage:
    """The leverage of every row of ``cells`` (columns food, action, sim_rate, real_rate: the
    pooled cells a comparison read, :attr:`CalibrationResult.compared_pooled_cells`)."""
    require_columns(cells, ("food", "action", "sim_rate", "real_rate"), "leverage (compared cells)")
    sim = cells["sim_rate"].to_numpy(dtype=float)
    real = cells["real_rate"].to_numpy(dtype=float)
    if len(sim) < 2 or not (np.all(np.isfinite(sim)) and np.all(np.isfinite(real))):
        raise BitesimError("leverage needs >= 2 cells, each with a simulated and a real rate")
    base = spearman(sim, real)
    if not np.isfinite(base):
        raise BitesimError("the simulated or the real rates never vary: no Spearman to move")
    error = np.abs(sim - real)
    mae = float(error.mean())
    out = []
    for i, (food, action) in enumerate(zip(cells["food"], cells["action"], strict=True)):
        moved = sim.copy()
        moved[i] = real[i]
        out.append(
            CellLeverage(
                food=str(food),
                action=str(action),
                sim_rate=float(sim[i]),
                real_rate=float(real[i]),
                spearman_gain=float(spearman(moved, real) - base),
                mae_gain=float(-error[i] / len(sim)),
            )
        )
    # A cell whose move leaves one side constant has no Spearman: it sorts last.
    out.sort(key=lambda c: (-np.nan_to_num(c.spearman_gain, nan=-np.inf), c.food, c.action))
    return Leverage(spearman=float(base), mae=mae, cells=tuple(out))
