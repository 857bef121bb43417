"""The paper's full evaluation (method.md, "Evaluation protocol").

1. LinUCB tuning: for each pretraining setting (none; best pitch TV; TA or TV; TA or VS) and
   each alpha, run LinUCB online on D_v for every data seed; choose the alpha with the best
   mean r_kappa under the reading's kappa rule and ties (ties: higher r_task, then the
   smaller alpha), unless the tuning cannot tell it from others: then, of those within one
   paired standard error of it, the one nearest the paper's 0.1 (:func:`choose_alpha`).
2. Evaluation with the tuned alpha, pretrained on D_p: LinUCB, Exp-Decay (every c x policy
   seed) and LinUCB-QG (every w, once per workload model, since its decisions depend on the
   workload) for every data seed.

Episodes depend only on (method, hyperparameter, alpha, pretraining, data seed, policy
seed, and for LinUCB-QG the workload model); each such cell runs once, in parallel over one
process pool, with LinUCB's ridge state in the dual form over the dataset's rows
(:mod:`learning.bandits.gram`, equal to the primal model to rounding), and every w_task,
workload model and weighted metric is computed from the stored per-episode summaries.
LinUCB and Exp-Decay never look at the workload, so their episodes serve both workload
models; the evaluation's LinUCB episodes are the tuning's.

What the paper leaves open in the scoring (the scale of r_CL, re-picking the setting per
w_task or holding the one chosen at 0.7, kappa's rule and ties) is a
:class:`learning.readings.Reading`;
the episodes do not depend on it, so :meth:`ExperimentResult.tables_for` scores the same
episodes under any reading. When the tuned alpha lies on an edge of the grid, the grid is
extended past that edge (``alpha_extensions`` times, by factors of 2) and the tuning reports
its whole curve. Likewise, when a querying method's chosen setting (c of Exp-Decay, w of
LinUCB-QG, under the config's reading) lies on an edge of its grid, that grid is extended past
the edge (``setting_extensions`` times, by factors of 2) and the new settings are run
(:func:`extend_settings`). Seeds come from the master seed's named streams
(:mod:`learning.seeds`): the same master seed gives bit-identical tables.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd

from learning.bandit_data import PRETRAIN_SETTINGS, BanditDataset
from learning.bandits import LinearUCBModel, LinUCBConfig
from learning.bandits.gram import GramUCBModel, gram_matrix
from learning.bandits.registry import REGISTRY, make_policy, policy_config
from learning.environment import EnvConfig, Replay, plan_episode, prepare_contexts, run_episode
from learning.readings import DEFAULT_READING, Reading
from learning.scoring import summarise
from learning.seeds import generator
from learning.workload import MODELS
from manipulation.errors import ConfigError

EVAL_PRETRAIN = "TA_or_TV"  # D_p
# How episodes hold LinUCB's ridge state: "dual" over the replay's rows with their Gram
# matrix (learning.bandits.gram, the fast default) or "primal" over the contexts
# (LinearUCBModel, the online loop's; equal to rounding, kept as the reference).
REPRESENTATIONS = ("dual", "primal")
# The paper's own tuned alpha (shared/docs/method.md: "the paper's convergence peaked inside
# its alpha grid, at 0.1"): the choice among alphas the tuning cannot tell apart.
PAPER_ALPHA = 0.1
# How the tuning's alpha may be chosen (:func:`choose_alpha`), the default first.
ALPHA_CHOICE_RULES = {
    "paired_se": (
        "the best mean convergence, unless other alphas lie within one standard error of it, "
        "paired by pretraining setting and data seed; then, of those, the one nearest the "
        f"paper's {PAPER_ALPHA:g}"
    ),
    "argmax": "the best mean convergence",
}
ALPHA_CHOICES = tuple(ALPHA_CHOICE_RULES)


@dataclass(frozen=True)
class ExperimentConfig:
    """The grid of the whole evaluation. ``alpha=None`` uses the tuned alpha.
    ``alpha_extensions`` / ``setting_extensions``: how many times the alphas' grid, and each
    querying method's grid of settings (``c_values``, ``w_values``) per edge, may be extended
    past an edge on which the chosen value lies (0: the grids as given)."""

    alphas: tuple[float, ...] = (0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.2, 0.3, 0.5)
    pretrain_settings: tuple[str, ...] = ("none", "TV", "TA_or_TV", "TA_or_VS")
    c_values: tuple[float, ...] = (0.1, 0.2, 0.5, 1.0)
    w_values: tuple[float, ...] = (2.0, 10.0, 30.0, 60.0, 100.0, 200.0)
    w_tasks: tuple[float, ...] = (0.4, 0.5, 0.6, 0.7)
    workloads: tuple[str, ...] = ("main", "delayed")
    seeds: int = 5
    policy_seeds: int = 5
    master_seed: int = 0
    lam: float = 0.1
    bias: bool = True
    alpha: float | None = None
    reading: Reading = DEFAULT_READING
    alpha_extensions: int = 3
    setting_extensions: int = 3
    alpha_choice: str = "paired_se"
    representation: str = "dual"
    env: EnvConfig = field(default_factory=EnvConfig)

    def __post_init__(self) -> None:
        for name in ("seeds", "policy_seeds"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ConfigError(name, v, "an int >= 1")
        seed = self.master_seed
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise ConfigError("master_seed", seed, "a non-negative integer")
        if not self.alphas:
            raise ConfigError("alphas", self.alphas, "at least one value")
        for a in self.alphas:
            LinUCBConfig(alpha=a, lam=self.lam)
        if self.alpha is not None:  # a fixed evaluation alpha is checked before any work
            LinUCBConfig(alpha=self.alpha, lam=self.lam)
        for kind in REGISTRY.values():  # every swept hyperparameter value is valid
            for value in getattr(self, kind.grid) if kind.grid else ():
                kind.config(LinUCBConfig(lam=self.lam), value)
        for s in self.pretrain_settings:
            if s not in PRETRAIN_SETTINGS:
                raise ConfigError("pretrain_settings", s, PRETRAIN_SETTINGS)
        for name in self.workloads:
            if name not in MODELS:
                raise ConfigError("workloads", name, MODELS)
        for w in self.w_tasks:
            if not 0 < w < 1:
                raise ConfigError("w_tasks", w, "numbers in (0, 1)")
        if not isinstance(self.reading, Reading):
            raise ConfigError("reading", self.reading, "a learning.readings.Reading")
        if self.reading.held_at not in self.w_tasks:
            raise ConfigError("reading.held_at", self.reading.held_at, self.w_tasks)
        if self.alpha_choice not in ALPHA_CHOICES:
            raise ConfigError("alpha_choice", self.alpha_choice, ALPHA_CHOICES)
        if self.representation not in REPRESENTATIONS:
            raise ConfigError("representation", self.representation, REPRESENTATIONS)
        for name in ("alpha_extensions", "setting_extensions"):
            ext = getattr(self, name)
            if not isinstance(ext, int) or isinstance(ext, bool) or ext < 0:
                raise ConfigError(name, ext, "an int >= 0")

    def quick(self) -> ExperimentConfig:
        """A small grid for smoke runs."""
        return replace(
            self,
            alphas=(0.01, 0.1, 0.5),
            pretrain_settings=("none", "TA_or_TV"),
            c_values=(0.2, 1.0),
            w_values=(10.0, 60.0, 200.0),
            seeds=min(self.seeds, 2),
            policy_seeds=min(self.policy_seeds, 2),
        )


@dataclass(frozen=True, order=True)
class Cell:
    """One episode to run: everything its decisions depend on."""

    method: str
    param: float  # the policy's hyperparameter (c of Exp-Decay, w of LinUCB-QG); nan: none
    alpha: float
    pretrain: str
    data_seed: int
    policy_seed: int
    workload: str  # decision-time workload model ("" when the policy ignores it)

    def key(self) -> tuple:
        return (
            self.method,
            repr(self.param),
            self.alpha,
            self.pretrain,
            self.data_seed,
            self.policy_seed,
            self.workload,
        )


# --------------------------------------------------------------------- workers
_STATE: dict = {}


def _limit_blas_threads() -> None:
    try:  # threadpoolctl is optional; spawned workers also get *_NUM_THREADS=1
        from threadpoolctl import threadpool_limits

        _STATE["blas_limit"] = threadpool_limits(1)
    except ImportError:  # pragma: no cover
        pass


def _init_worker(data: BanditDataset, config: ExperimentConfig, gram: np.ndarray) -> None:
    _limit_blas_threads()
    replay = Replay(data, config.env)
    _STATE.update(replay=replay, config=config, models={}, foods={}, gram=gram)
    _, validation = data.split()
    _STATE["validation"] = validation


def _pretrained(setting: str) -> GramUCBModel | LinearUCBModel:
    """The model pretrained on ``setting``'s foods: in the dual form over the replay's rows
    (:mod:`learning.bandits.gram`; episodes pass row indices as contexts) or, with
    ``representation="primal"``, over the contexts."""
    models = _STATE["models"]
    if setting not in models:
        replay: Replay = _STATE["replay"]
        cfg: ExperimentConfig = _STATE["config"]
        lin = LinUCBConfig(lam=cfg.lam, bias=cfg.bias)
        d = replay.contexts.shape[1]
        foods = replay.data.foods_with_best_pitch(PRETRAIN_SETTINGS[setting])
        rows = replay.data.rows_of(foods)
        if cfg.representation == "dual":
            model = GramUCBModel(lin, replay.n_actions, _STATE["gram"], d)
            if foods:
                model.pretrain(rows, replay.data.action[rows], replay.data.success[rows])
        else:
            model = LinearUCBModel(lin, replay.n_actions, d)
            if foods:
                model.pretrain(*replay.pretraining_rows(foods))
        models[setting] = model
    return models[setting]


def run_cell(cell: Cell) -> list[dict]:
    """Run one episode; one summary row per workload model it can be scored under."""
    replay: Replay = _STATE["replay"]
    cfg: ExperimentConfig = _STATE["config"]
    plan = plan_episode(
        replay, _STATE["validation"], generator(cfg.master_seed, "episode_plan", cell.data_seed)
    )
    steps = plan.n_steps
    model = _pretrained(cell.pretrain).copy(extra_capacity=steps)
    lin = LinUCBConfig(alpha=cell.alpha, lam=cfg.lam, bias=cfg.bias)
    rng = generator(cfg.master_seed, "policy", cell.policy_seed)
    n, d = replay.n_actions, replay.contexts.shape[1]
    config = policy_config(cell.method, lin, None if math.isnan(cell.param) else cell.param)
    policy = make_policy(cell.method, config, n, d, rng, model)
    decision_workload = MODELS[cell.workload] if cell.workload else None
    by_row = cfg.representation == "dual"
    record = run_episode(policy, replay, plan, decision_workload, by_row=by_row)
    scored = [cell.workload] if cell.workload else list(cfg.workloads)
    rows = []
    for name in scored:
        summary = record.summary(MODELS[name], cfg.env.convergence_window)
        rows.append({**asdict(cell), "scored_workload": name, **summary})
    return rows


# --------------------------------------------------------------------- the sweep
class CellRunner:
    """Runs cells in one spawn process pool kept for the whole experiment (serially when
    ``workers <= 1``), each batch with a tqdm progress bar. Use as a context manager."""

    _BLAS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

    def __init__(self, data: BanditDataset, config: ExperimentConfig, gram, workers: int):
        from manipulation.pools import WorkerPool

        # Spawned workers (no Drake, no fork of a process holding torch threads), each
        # with one BLAS thread: the cells are small matrix products, two cores are two cells.
        self.pool = WorkerPool(
            workers, _init_worker, (data, config, gram), start_method="spawn",
            env={k: "1" for k in self._BLAS},
        )  # fmt: skip

    def __enter__(self) -> CellRunner:
        self.pool.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.pool.__exit__(*exc)

    def run(self, cells: list[Cell], desc: str) -> list[dict]:
        """Every cell's summary rows (in completion order)."""
        from tqdm import tqdm

        rows: list[dict] = []
        bar = tqdm(total=len(cells), desc=desc, unit="ep", file=sys.stderr,
                   dynamic_ncols=True, disable=not cells)  # fmt: skip
        for cell_rows in self.pool.map_unordered(run_cell, cells):
            rows.extend(cell_rows)
            bar.update()
        bar.close()
        return rows


def tuning_cells(config: ExperimentConfig, alphas: tuple[float, ...] | None = None) -> list[Cell]:
    """LinUCB episodes of the tuning: every pretraining setting x alpha x data seed."""
    return [
        Cell("LinUCB", float("nan"), a, s, i, 0, "")
        for s in config.pretrain_settings
        for a in (config.alphas if alphas is None else alphas)
        for i in range(config.seeds)
    ]


def evaluation_cells(config: ExperimentConfig, alpha: float) -> list[Cell]:
    """Every registered policy's episodes: each value of its grid, each policy seed if it
    flips coins, each workload model if it looks at the workload, every data seed."""
    cells = []
    for kind in REGISTRY.values():
        params = getattr(config, kind.grid) if kind.grid else (float("nan"),)
        cells += kind_cells(config, alpha, kind.name, params)
    return cells


def kind_cells(config: ExperimentConfig, alpha: float, method: str, params) -> list[Cell]:
    """One policy's evaluation episodes at the settings ``params``."""
    kind = REGISTRY[method]
    policy_seeds = range(config.policy_seeds) if kind.coin_flips else (0,)
    workloads = config.workloads if kind.uses_workload else ("",)
    return [
        Cell(kind.name, p, alpha, EVAL_PRETRAIN, i, j, m)
        for m in workloads
        for p in params
        for j in policy_seeds
        for i in range(config.seeds)
    ]


def tuning_once(tuning: pd.DataFrame) -> pd.DataFrame:
    """The tuning's episodes scored under one workload model: LinUCB never asks, so its
    episodes are the same under each, and every one is listed once per model."""
    return tuning[tuning["scored_workload"] == tuning["scored_workload"].iloc[0]]


def alpha_curve(tuning: pd.DataFrame, kappa_column: str = "r_kappa") -> pd.DataFrame:
    """Mean convergence (``kappa_column``) and r_task per alpha over every pretraining
    setting and data seed, in alpha order: the whole tuning curve."""
    once = tuning_once(tuning)
    curve = once.groupby("alpha")[[kappa_column, "r_task"]].mean().reset_index()
    return curve.rename(columns={kappa_column: "r_kappa"}).sort_values("alpha")


def choose_alpha(
    tuning: pd.DataFrame, kappa_column: str = "r_kappa", rule: str = "paired_se"
) -> float:
    """The tuned alpha, from the tuning's episodes.

    ``argmax``: the alpha with the best mean convergence (ties: higher r_task, then smaller
    alpha). ``paired_se`` (the default): the same best alpha, unless others lie within one
    standard error of it, their convergence paired with the best's episode by episode (the
    same pretraining setting and data seed). The tuning cannot tell those apart, and of them
    the one nearest the paper's own tuned alpha (:data:`PAPER_ALPHA`, on a log scale; ties
    the smaller) is chosen. Alphas not run on every episode of the others (none, as the grid
    is extended on every setting and seed) are left out of the comparison."""
    if rule not in ALPHA_CHOICES:
        raise ConfigError("alpha_choice", rule, ALPHA_CHOICES)
    means = alpha_curve(tuning, kappa_column).round(12)
    means = means.sort_values(["r_kappa", "r_task", "alpha"], ascending=[False, False, True])
    best = float(means["alpha"].iloc[0])
    if rule == "argmax":
        return best
    return nearest_paper_alpha(best, indistinguishable_alphas(tuning, kappa_column, best))


def indistinguishable_alphas(tuning: pd.DataFrame, kappa_column: str, best: float) -> list[float]:
    """The alphas whose convergence lies within one paired standard error of ``best``'s
    (``best`` included): mean (best - alpha) over the episodes both ran <= its standard
    error. With a single episode per alpha no standard error exists: only ``best``."""
    wide = (
        tuning_once(tuning)
        .pivot_table(
            index=["pretrain", "data_seed"], columns="alpha", values=kappa_column, aggfunc="mean"
        )
        .dropna(axis=1)
    )
    if best not in wide.columns or len(wide) < 2:
        return [best]
    close = []
    for alpha in wide.columns:
        diff = (wide[best] - wide[alpha]).to_numpy(dtype=float)
        se = float(np.std(diff, ddof=1) / np.sqrt(len(diff)))
        if float(np.mean(diff)) <= se + 1e-12:
            close.append(float(alpha))
    return close


def nearest_paper_alpha(best: float, candidates: list[float]) -> float:
    """Of ``candidates``, the alpha nearest :data:`PAPER_ALPHA` on a log scale (ties: the
    smaller); ``best`` if there are none."""
    if not candidates:
        return best
    return min(candidates, key=lambda a: (abs(math.log(a / PAPER_ALPHA)), a))


def alpha_edge(alphas, alpha: float) -> str:
    """ "top" or "bottom" when ``alpha`` (or any swept value) is the largest or smallest of
    the grid, else ""."""
    grid = sorted(alphas)
    if len(grid) < 2:
        return ""
    return "top" if alpha == grid[-1] else "bottom" if alpha == grid[0] else ""


def extended_alpha(alphas, edge: str) -> float:
    """The next value past ``edge`` of the grid (of alphas, or of a policy's settings):
    twice the largest or half the smallest."""
    grid = sorted(alphas)
    return grid[-1] * 2.0 if edge == "top" else grid[0] / 2.0


def chosen_edges(tables: dict, grids: dict) -> list[tuple[str, str, float]]:
    """(method, edge, value) for every swept method whose setting chosen in one of the
    best-setting ``tables`` lies on the top or bottom of its grid (``grids``: method ->
    values; a grid of one value has no edge), each once, in table order."""
    found = []
    for table in tables.values():
        for method, param in zip(table["method"], table["param"], strict=True):
            if method not in grids:
                continue
            edge = alpha_edge(grids[method], float(param))
            if edge and (method, edge, float(param)) not in found:
                found.append((method, edge, float(param)))
    return found


def episodes_frame(rows: list[dict]) -> pd.DataFrame:
    """The evaluation's episode rows in their one order (method, setting in grid order,
    workload, seeds): the order :func:`learning.scoring.summarise` breaks ties by."""
    sort_cols = ["method", "param", "workload", "data_seed", "policy_seed", "scored_workload"]
    return pd.DataFrame(rows).sort_values(sort_cols, kind="stable").reset_index(drop=True)


def extend_settings(
    config: ExperimentConfig, alpha: float, runner: CellRunner, rows: list[dict]
) -> tuple[list[dict], dict, list[str]]:
    """While a querying method's chosen setting (under ``config.reading``, in any of the
    best-setting tables) lies on an edge of its grid, extend that grid past the edge (twice
    the largest or half the smallest value, at most ``config.setting_extensions`` times per
    method and edge) and run the new setting's episodes. Returns (every evaluation row, the
    grids run: method -> values in grid order, notes)."""
    grids = {k.name: tuple(sorted(getattr(config, k.grid))) for k in REGISTRY.values() if k.grid}
    added: dict[tuple[str, str], int] = {}
    notes: list[str] = []
    while True:
        _, tables = summarise(episodes_frame(rows), config)
        new_cells = []
        for method, edge, value in chosen_edges(tables, grids):
            param = REGISTRY[method].param
            if added.get((method, edge), 0) >= config.setting_extensions:
                n = config.setting_extensions
                note = f"{method}'s best {param} {value:g} " + (
                    f"is still the {edge} of its grid after {n} extensions"
                    if n
                    else f"lies on the {edge} of its grid (not extended)"
                )
                if note not in notes:
                    notes.append(note)
                continue
            new = extended_alpha(grids[method], edge)
            notes.append(
                f"{method}'s best {param} {value:g} on its grid's {edge} edge: "
                f"grid extended to {new:g}"
            )
            added[(method, edge)] = added.get((method, edge), 0) + 1
            grids[method] = tuple(sorted((*grids[method], new)))
            new_cells += kind_cells(config, alpha, method, (new,))
        if not new_cells:
            return rows, grids, notes
        rows = rows + runner.run(new_cells, "evaluation+")


def replay_gram(data: BanditDataset, config: ExperimentConfig) -> np.ndarray:
    """The Gram matrix of the replay's scaled feature rows (what every worker shares)."""
    return gram_matrix(prepare_contexts(data.contexts, config.env.scaling), config.bias)


def tune(config: ExperimentConfig, runner: CellRunner) -> tuple[pd.DataFrame, float, list[str]]:
    """Run the tuning; while the best alpha lies on an edge of the grid, extend the grid past
    it (at most ``config.alpha_extensions`` times). Returns (tuning episodes, alpha, notes)."""
    kappa = config.reading.kappa_column
    alphas = tuple(config.alphas)
    rows = runner.run(tuning_cells(config), "tuning")
    notes: list[str] = []
    for _ in range(config.alpha_extensions + 1):
        alpha = choose_alpha(pd.DataFrame(rows), kappa, config.alpha_choice)
        edge = alpha_edge(alphas, alpha)
        if not edge:
            break
        if len(alphas) - len(config.alphas) >= config.alpha_extensions:
            notes.append(
                f"the best alpha {alpha:g} is still the {edge} of the grid after "
                f"{config.alpha_extensions} extensions: the curve has no interior peak"
            )
            break
        new = extended_alpha(alphas, edge)
        notes.append(f"best alpha {alpha:g} on the grid's {edge} edge: grid extended to {new:g}")
        alphas = (*alphas, new)
        rows += runner.run(tuning_cells(config, (new,)), "tuning+")
    return pd.DataFrame(rows), alpha, notes


@dataclass
class ExperimentResult:
    """Everything the experiment produced (also written to the output folder)."""

    config: ExperimentConfig
    alpha: float
    tuning: pd.DataFrame  # one row per tuning episode
    episodes: pd.DataFrame  # one row per evaluation episode x scored workload
    tables: dict  # (workload, metric) -> best-per-method table (DataFrame), config.reading
    settings: pd.DataFrame  # every setting x workload x w_task with its weighted metrics
    seconds: float = 0.0
    files: list = field(default_factory=list)
    tuning_notes: list = field(default_factory=list)
    grids: dict = field(default_factory=dict)  # method -> the settings run (extensions included)
    setting_notes: list = field(default_factory=list)  # how the settings' grids were extended

    def tables_for(self, reading: Reading) -> tuple[pd.DataFrame, dict]:
        """(settings, tables) of the same episodes scored under another reading."""
        return summarise(self.episodes, self.config, reading)

    def added_settings(self, method: str) -> tuple[float, ...]:
        """The settings of ``method`` that the grid's extensions added (in grid order; none
        for a method without a swept setting)."""
        given = set(getattr(self.config, REGISTRY[method].grid))
        return tuple(v for v in self.grids.get(method, ()) if v not in given)


def run_experiment(
    data: BanditDataset, config: ExperimentConfig = ExperimentConfig(), workers: int | None = None
) -> ExperimentResult:
    """Run tuning and evaluation; returns the raw episodes and the per-table summaries."""
    start = time.perf_counter()
    data.split()  # fail early on an unusable dataset
    workers = workers or os.cpu_count() or 1
    gram = replay_gram(data, config) if config.representation == "dual" else None
    with CellRunner(data, config, gram, workers) as runner:
        tuning, tuned, notes = tune(config, runner)
        alpha = config.alpha if config.alpha is not None else tuned
        done = {
            Cell(**{k: r[k] for k in Cell.__dataclass_fields__}).key()
            for r in tuning.to_dict("records")
        }
        evaluation = evaluation_cells(config, alpha)
        fresh = [c for c in evaluation if c.key() not in done]
        eval_rows = runner.run(fresh, "evaluation")
        keys = {c.key() for c in evaluation}
        reused = [
            r
            for r in tuning.to_dict("records")
            if Cell(**{k: r[k] for k in Cell.__dataclass_fields__}).key() in keys
        ]
        rows, grids, setting_notes = extend_settings(config, alpha, runner, reused + eval_rows)
    episodes = episodes_frame(rows)
    tuning = tuning.sort_values(
        ["pretrain", "alpha", "data_seed", "scored_workload"], kind="stable"
    ).reset_index(drop=True)
    settings, tables = summarise(episodes, config)
    return ExperimentResult(
        config, alpha, tuning, episodes, tables, settings, time.perf_counter() - start, [], notes,
        grids, setting_notes,
    )  # fmt: skip
