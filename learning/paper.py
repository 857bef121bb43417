"""``bitesim paper``: the paper's evaluation reproduced side by side with its numbers.

For each dataset - the real robot's success table with synthetic linear contexts
(:mod:`learning.real_table`), the shipped simulated dataset with the trained network's
contexts, and the original public format when given - the full experiment runs once
(:func:`learning.experiment.run_experiment`, the default reading's tuned alpha), and its
episodes are scored under every reading of what the paper leaves open
(:data:`learning.readings.ALL_READINGS`). The output is

* the paper's claims checked under every reading on every dataset (``claims.csv``);
* the default reading's tables next to the paper's published numbers
  (``tables_<dataset>.csv``; ``models/reference/paper_results.csv``);
* the tuning curve under each kappa reading (``tuning_<dataset>.csv``);
* Pareto plots in the paper's style (``pareto_<dataset>_<workload>_<kind>.png``);
* ``paper_comparison.md`` (written by :mod:`learning.paper_report`), which says which
  reading reproduces which numbers and claims.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from learning import experiment
from learning.paper_claims import CHECKS, check_claims
from learning.readings import ALL_READINGS, DEFAULT_READING, Reading
from learning.scoring import METHODS, METRIC_KINDS
from manipulation.errors import BitesimError

METHOD_TITLES = {"LinUCB": "LinUCB", "Exp-Decay": "Exp-Decay (Exp-Query)", "LinUCB-QG": "LinUCB-QG"}
MAIN_W_TASK = 0.7


def _paper_csv() -> Path:
    import models

    return Path(models.__file__).resolve().parent / "reference" / "paper_results.csv"


PAPER_CSV = _paper_csv()


# --------------------------------------------------------------------- the paper's numbers
def paper_numbers(path: Path = PAPER_CSV) -> pd.DataFrame:
    """The paper's published numbers (``paper_results.csv``) plus the cells they determine,
    marked ``derived``: r_task at w_task 0.7 (r_task = (M - 0.3 r_CL) / 0.7) and M_wt at
    w_task 0.4-0.6 from Table 1's r_task and r_CL (the paper's Tables 4, 5, 8 and 9 repeat
    them at every w_task)."""
    if not Path(path).is_file():
        raise BitesimError(f"{path}: the paper's reference numbers are missing")
    quoted = pd.read_csv(path, dtype={"workload": str, "metric": str})
    rows = quoted.to_dict("records")
    table1 = quoted[(quoted["table"] == "1") & (quoted["w_task"] == MAIN_W_TASK)]
    for method in METHODS:
        mine = table1[table1["method"] == method].set_index("quantity")["value"]
        if not {"M", "r_cl"} <= set(mine.index):
            continue
        r_task = (mine["M"] - (1 - MAIN_W_TASK) * mine["r_cl"]) / MAIN_W_TASK
        base = dict(workload="main", metric="M_wt", method=method, source="derived")
        rows.append({**base, "table": "1", "w_task": MAIN_W_TASK, "quantity": "r_task",
                     "value": r_task})  # fmt: skip
        for w_task in (0.4, 0.5, 0.6):
            m = w_task * r_task + (1 - w_task) * mine["r_cl"]
            rows.append({**base, "table": "4", "w_task": w_task, "quantity": "M", "value": m})
    return pd.DataFrame(rows)


def paper_value(numbers: pd.DataFrame, workload, metric, w_task, method, quantity):
    """(value, source) of one paper cell, or (None, "") when the repository lacks it."""
    sel = numbers[
        (numbers["workload"] == workload)
        & (numbers["metric"] == metric)
        & np.isclose(numbers["w_task"].astype(float), w_task)
        & (numbers["method"] == method)
        & (numbers["quantity"] == quantity)
    ]
    if sel.empty:
        return None, ""
    return float(sel["value"].iloc[0]), str(sel["source"].iloc[0])


# --------------------------------------------------------------------- running
@dataclass(frozen=True)
class PaperConfig:
    """What ``bitesim paper`` runs: the experiment grid, the workers, the real table's
    context dimension and its number of seeds (each seed draws new synthetic contexts and
    is the experiment's master seed offset), and whether to include the shipped dataset."""

    experiment: experiment.ExperimentConfig = experiment.ExperimentConfig()
    workers: int = 2
    real_dim: int = 2048
    real_seeds: int = 5
    shipped: bool = True
    original: Path | None = None

    def __post_init__(self) -> None:
        for name in ("workers", "real_dim", "real_seeds"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise BitesimError(f"PaperConfig.{name} must be an int >= 1, got {v!r}")


@dataclass
class DatasetRun:
    """One dataset's experiment at one seed, and its claims under every reading."""

    key: str
    title: str
    seed: int
    description: str
    result: experiment.ExperimentResult
    claims: dict  # Reading -> list[Claim]
    tuned: dict  # Reading -> the alpha its kappa reading would tune
    tables: dict  # Reading -> its best-setting tables {(workload, metric): DataFrame}


def datasets(config: PaperConfig) -> list[tuple[str, str, int, object]]:
    """(key, title, seed, BanditDataset) of every run: the real table once per seed, the
    shipped dataset and the original file once (seed 0)."""
    from learning import bandit_data, real_table, shipped

    # The user's file first: a bad one is refused before the shipped data is built.
    original = bandit_data.load_original(config.original) if config.original else None
    title = "the real robot's success table (synthetic linear contexts)"
    out = [
        ("real", title, seed, real_table.real_robot_dataset(dim=config.real_dim, seed=seed))
        for seed in range(config.real_seeds)
    ]
    if config.shipped:
        if not shipped.has_trial_dataset():
            raise BitesimError(f"no shipped trial dataset at {shipped.DATASET_DIR}")
        shipped.ensure_bandit_data()
        data = bandit_data.load_trials(shipped.TRIALS, shipped.CONTEXTS)
        title = "the shipped simulated dataset (the trained network's contexts)"
        out.append(("shipped", title, 0, data))
    if original is not None:
        out.append(("original", f"the original public format ({config.original})", 0, original))
    return out


def run_dataset(
    key: str, title: str, seed: int, data, config: PaperConfig, say=print
) -> DatasetRun:
    """The experiment on one dataset (master seed offset by ``seed``) and its claims under
    every reading."""
    description = data.describe()
    say(f"{key} (seed {seed}): {description}")
    grid = replace(config.experiment, master_seed=config.experiment.master_seed + seed)
    result = experiment.run_experiment(data, grid, workers=config.workers)
    claims, tuned, tables = {}, {}, {}
    for reading in ALL_READINGS:
        tables[reading] = result.tables_for(reading)[1]
        claims[reading] = check_claims(tables[reading])
        tuned[reading] = experiment.choose_alpha(
            result.tuning, reading.kappa_column, config.experiment.alpha_choice
        )
    return DatasetRun(key, title, seed, description, result, claims, tuned, tables)


# The kappa reading that counts any best action tried within 10 trials, tuned under its own
# rule: the evidence against it as the default (the tuning runs off the grid's top).
WITHIN_READING = Reading(kappa_rule="within", kappa_ties="any")
WITHIN_KEY = "real-within-tuned"


def run_paper(config: PaperConfig = PaperConfig(), say=print) -> list[DatasetRun]:
    """Every dataset's experiment (see the module docstring), plus the real table's first
    seed tuned under ``WITHIN_READING`` (key ``WITHIN_KEY``, for the evidence only)."""
    runs = []
    for key, title, seed, data in datasets(config):
        runs.append(run_dataset(key, title, seed, data, config, say))
        if key == "real" and seed == 0:
            within = replace(config, experiment=replace(config.experiment, reading=WITHIN_READING))
            runs.append(run_dataset(WITHIN_KEY, title, seed, data, within, say))
    return runs


def by_dataset(runs: list[DatasetRun]) -> dict[str, list[DatasetRun]]:
    """Runs grouped by dataset key, in order."""
    groups: dict[str, list[DatasetRun]] = {}
    for run in runs:
        groups.setdefault(run.key, []).append(run)
    return groups


def holds_count(runs: list[DatasetRun], reading: Reading) -> list[int]:
    """Per claim, the number of the runs (seeds) in which it holds under ``reading``."""
    return [sum(run.claims[reading][i].holds for run in runs) for i in range(len(CHECKS))]


def claims_on_given_grids(run: DatasetRun, reading: Reading = DEFAULT_READING) -> list:
    """The claims under ``reading`` scored from the same episodes without the settings the
    grids' extensions added (:func:`learning.experiment.extend_settings`): what holds on the
    grids as configured."""
    from learning.scoring import summarise

    result, episodes = run.result, run.result.episodes
    keep = pd.Series(True, index=episodes.index)
    for method in result.grids:
        added = result.added_settings(method)
        keep &= ~((episodes["method"] == method) & episodes["param"].isin(added))
    return check_claims(summarise(episodes[keep], result.config, reading)[1])


# --------------------------------------------------------------------- tables
def claims_table(runs: list[DatasetRun]) -> pd.DataFrame:
    """One row per (dataset, reading, claim)."""
    rows = []
    for run in runs:
        for reading, claims in run.claims.items():
            for c in claims:
                rows.append(
                    {
                        "dataset": run.key,
                        "seed": run.seed,
                        "reading": reading.label,
                        "default": reading == DEFAULT_READING,
                        "claim": c.key,
                        "holds": c.holds,
                        "detail": c.detail,
                    }
                )
    return pd.DataFrame(rows)


def side_by_side(run: DatasetRun, numbers: pd.DataFrame) -> pd.DataFrame:
    """The default reading's best-setting rows with the paper's numbers beside them."""
    rows = []
    reward_of = METRIC_KINDS
    for (workload, metric), table in run.result.tables.items():
        reward = reward_of[metric]
        for _, r in table.iterrows():
            w_task, method = float(r["w_task"]), r["method"]
            paper_m, m_src = paper_value(numbers, workload, metric, w_task, method, "M")
            paper_r, _ = paper_value(numbers, workload, metric, MAIN_W_TASK, method, reward)
            paper_f, _ = paper_value(numbers, workload, metric, MAIN_W_TASK, method, "f_q")
            paper_c, _ = paper_value(numbers, workload, metric, MAIN_W_TASK, method, "r_cl")
            rows.append(
                {
                    "dataset": run.key,
                    "workload": workload,
                    "metric": metric,
                    "w_task": w_task,
                    "method": method,
                    "setting": r["setting"],
                    "reward": reward,
                    "reward_mean": r[f"{reward}_mean"],
                    "r_cl_mean": r["r_cl_mean"],
                    "f_q_mean": r["f_q_mean"],
                    "M_mean": r[f"{metric}_mean"],
                    "M_std": r[f"{metric}_std"],
                    "paper_M": paper_m,
                    "paper_M_source": m_src,
                    "paper_reward": paper_r,
                    "paper_r_cl": paper_c,
                    "paper_f_q": paper_f,
                }
            )
    return pd.DataFrame(rows)


def tuning_table(run: DatasetRun) -> pd.DataFrame:
    """The whole tuning curve (mean over pretraining settings and seeds) per kappa reading,
    with the alpha that reading tunes marked ``chosen``."""
    frames = []
    for rule in ("within", "last"):
        for ties in ("any", "first"):
            reading = Reading(kappa_rule=rule, kappa_ties=ties)
            curve = experiment.alpha_curve(run.result.tuning, reading.kappa_column)
            curve.insert(0, "kappa", f"{rule}/{ties}")
            curve.insert(0, "dataset", run.key)
            curve["chosen"] = np.isclose(curve["alpha"], run.tuned[reading])
            frames.append(curve)
    return pd.concat(frames, ignore_index=True)
