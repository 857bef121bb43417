"""The paper's comparison: the real table as a dataset, the paper's numbers, its claims on
the real table, the tuning's grid extension, `bitesim paper` and the online defaults."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from learning import experiment, online, paper
from learning.calibration import POOLED, load_reference
from learning.paper_claims import check_claims
from learning.readings import DEFAULT_READING, Reading
from learning.real_table import real_robot_counts, real_robot_dataset
from manipulation.primitives import ACTIONS

ROOT = Path(__file__).resolve().parents[1]
REAL_DIM = 256  # the claims tests' context dimension (the report uses 2048)


@pytest.fixture(scope="module")
def real():
    return real_robot_dataset(dim=REAL_DIM, seed=0)


def test_the_real_dataset_has_the_robots_labels(real):
    reference = load_reference()
    pooled = reference[reference["scene"] == POOLED]
    table = real.success_table()
    for r in pooled.itertuples():
        f = real.food_names.index(r.food)
        assert table[f, ACTIONS.index(r.action)] == pytest.approx(r.rate, abs=5e-4)
    # untried rolls copy roll 0 of the same pitch (banana, lettuce, spinach)
    for food in ("banana", "lettuce", "spinach"):
        f = real.food_names.index(food)
        for pitch in ("VS", "TV", "TA"):
            a0, a90 = ACTIONS.index(f"{pitch}-0"), ACTIONS.index(f"{pitch}-90")
            assert table[f, a0] == table[f, a90]
    counts = real_robot_counts()
    assert real.n_rows == sum(c[3] for c in counts)
    assert sum(real.success) == sum(c[4] for c in counts)
    dp, dv = real.split()
    assert [real.food_names[f] for f in dp] == ["banana", "grape", "spinach"]
    assert len(dv) == 7


def test_the_real_datasets_contexts_are_linear_in_the_success_table(real):
    """A least-squares map from context to the food's success rates fits almost exactly."""
    X = np.hstack([real.contexts, np.ones((real.n_rows, 1))])
    Y = real.success_table()[real.food]
    coef, *_ = np.linalg.lstsq(X, Y, rcond=None)
    baseline = np.abs(Y - Y.mean(axis=0)).mean()  # one rate per action for every food
    assert np.abs(X @ coef - Y).mean() < min(0.05, baseline / 4)
    again = real_robot_dataset(dim=REAL_DIM, seed=0)
    assert np.array_equal(again.contexts, real.contexts)
    assert np.array_equal(again.success, real.success)
    other = real_robot_dataset(dim=REAL_DIM, seed=1)
    assert not np.array_equal(other.contexts, real.contexts)


def test_the_papers_numbers_and_what_follows_from_them():
    numbers = paper.paper_numbers()
    value, source = paper.paper_value(numbers, "main", "M_wt", 0.7, "LinUCB-QG", "M")
    assert (value, source) == (0.532, "quoted")
    r_task, source = paper.paper_value(numbers, "main", "M_wt", 0.7, "LinUCB-QG", "r_task")
    assert source == "derived" and r_task == pytest.approx((0.532 + 0.3 * 0.139) / 0.7)
    # Table 4 from Table 1's r_task and r_CL: LinUCB leads at 0.4, LinUCB-QG at 0.6
    m = {
        (w, k): paper.paper_value(numbers, "main", "M_wt", w, k, "M")[0]
        for w in (0.4, 0.6)
        for k in ("LinUCB", "LinUCB-QG")
    }
    assert m[(0.4, "LinUCB")] > m[(0.4, "LinUCB-QG")] and m[(0.6, "LinUCB-QG")] > m[(0.6, "LinUCB")]
    assert paper.paper_value(numbers, "delayed", "M_wc", 0.7, "LinUCB", "M") == (None, "")


@pytest.fixture(scope="module")
def real_result(real):
    return experiment.run_experiment(real, experiment.ExperimentConfig(), workers=2)


@pytest.fixture(scope="module")
def real_claims(real_result):
    return {c.key: c for c in check_claims(real_result.tables)}


@pytest.mark.parametrize("key", ["qg_best_at_main", "qg_highest_rewards"])
def test_the_papers_main_claims_hold_on_the_real_table(real_claims, key):
    assert real_claims[key].holds, real_claims[key].detail


def test_linucb_converges_less_than_the_querying_methods(real_result):
    t = real_result.tables[("main", "M_wc")]
    t = t[t["w_task"] == 0.7].set_index("method")["r_kappa_mean"]
    assert t["LinUCB"] < t["Exp-Decay"] < t["LinUCB-QG"]


@pytest.mark.xfail(
    strict=True,
    reason="documented in docs/paper_comparison.md: Exp-Decay's isolated queries (items in "
    "blocks of 10 attempts) cost next to nothing under the time-delayed model",
)
def test_the_delayed_model_hurts_exp_decay_far_more(real_claims):
    assert real_claims["delayed_hurts_exp_decay"].holds


def test_the_tuning_peaks_inside_the_grid_under_the_default_kappa(real_result):
    assert experiment.alpha_edge(real_result.config.alphas, real_result.alpha) == ""
    assert real_result.tuning_notes == []


def test_the_tuning_extends_its_grid_past_the_top_edge(real):
    """Counting any hit within 10 trials rewards exploration: the best alpha sits on the
    grid's top, so the grid is extended (by factors of 2) and the notes say so."""
    config = experiment.ExperimentConfig(
        alphas=(0.25, 0.5),
        pretrain_settings=("none", "TA_or_TV"),
        seeds=2,
        policy_seeds=1,
        c_values=(1.0,),
        w_values=(10.0,),
        reading=Reading(kappa_rule="within", kappa_ties="any"),
        alpha_extensions=2,
        alpha_choice="argmax",  # the best mean wherever it lies (paired_se: elsewhere)
    )
    result = experiment.run_experiment(real, config, workers=1)
    alphas = sorted(result.tuning["alpha"].unique())
    assert alphas == [0.25, 0.5, 1.0, 2.0]
    assert len(result.tuning_notes) == 3 and "still the top" in result.tuning_notes[-1]
    assert "grid extended to 1" in result.tuning_notes[0]
    assert result.alpha == 2.0
    curve = experiment.alpha_curve(result.tuning)
    assert list(curve["alpha"]) == alphas  # the whole curve, extension included


def test_claims_on_the_given_grids_are_a_run_without_the_extensions(real):
    """Scoring the extended run's episodes without the added settings gives exactly the
    claims of the same run with no extension (an episode depends only on its own cell)."""
    grid = experiment.ExperimentConfig(seeds=2, policy_seeds=1, alpha_extensions=0).quick()
    config = paper.PaperConfig(experiment=grid, workers=1)
    quiet = lambda *args: None  # noqa: E731
    extended = paper.run_dataset("real", "real", 0, real, config, say=quiet)
    plain_config = replace(config, experiment=replace(grid, setting_extensions=0))
    plain = paper.run_dataset("real", "real", 0, real, plain_config, say=quiet)
    assert any("extended to" in note for note in extended.result.setting_notes)
    assert not any("extended to" in note for note in plain.result.setting_notes)
    assert plain.result.grids == {"Exp-Decay": grid.c_values, "LinUCB-QG": grid.w_values}
    given = paper.claims_on_given_grids(extended)
    assert [(c.key, c.holds, c.detail) for c in given] == [
        (c.key, c.holds, c.detail) for c in plain.claims[DEFAULT_READING]
    ]


def test_bitesim_paper_writes_the_report(tmp_path, capsys, monkeypatch):
    import learning.cli
    from learning.cli import main

    monkeypatch.setattr(learning.cli, "SUBCOMMANDS", ["paper"])
    doc, out = tmp_path / "docs" / "paper_comparison.md", tmp_path / "docs" / "paper"
    args = ["paper", "--quick", "--no-shipped", "--real-dim", "16", "--real-seeds", "2"]
    assert main([*args, "--doc", str(doc), "--out", str(out), "--workers", "1"]) == 0
    text = doc.read_text()
    for needed in ("## The claims", "## Which reading", "Table 1", "(default)", "0.532"):
        assert needed in text
    claims = pd.read_csv(out / "claims.csv")
    assert set(claims["seed"]) == {0, 1}
    assert set(claims["dataset"]) == {"real", paper.WITHIN_KEY}
    assert len(claims) == (2 + 1) * 24 * 5  # (seeds + the within-tuned run) x readings x claims
    assert "Tuned under its own rule" in text
    assert (out / "pareto_real_main_task.png").read_bytes()[:4] == b"\x89PNG"
    for line in text.splitlines():  # every plot the report links exists
        if line.startswith("!["):
            assert (doc.parent / line.split("](")[1].rstrip(")")).is_file()
    capsys.readouterr()
    (tmp_path / "file").write_text("x")
    assert main(["paper", "--out", str(tmp_path / "file"), "--no-shipped"]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "not a file" in err, err
    assert main(["paper", "--workers", "0"]) == 2
    assert main(["paper", "--original", str(tmp_path / "nope.npy")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_online_defaults_are_the_evaluations_choice_on_the_shipped_dataset():
    """`bitesim online`'s default alpha, w and c are what `bitesim paper` chose on the
    shipped dataset (docs/paper/tables_shipped.csv, checked in)."""
    tables = pd.read_csv(ROOT / "docs" / "paper" / "tables_shipped.csv")
    chosen = tables[
        (tables["workload"] == "main") & (tables["metric"] == "M_wt") & (tables["w_task"] == 0.7)
    ].set_index("method")["setting"]
    assert chosen["LinUCB-QG"] == f"w={online.DEFAULT_W:g}"
    assert chosen["Exp-Decay"] == f"c={online.DEFAULT_C:g}"
    tuning = pd.read_csv(ROOT / "docs" / "paper" / "tuning_shipped.csv")
    mine = tuning[tuning["kappa"] == f"{DEFAULT_READING.kappa_rule}/{DEFAULT_READING.kappa_ties}"]
    assert mine[mine["chosen"]]["alpha"].tolist() == [online.DEFAULT_ALPHA]
    config = online.OnlineConfig(foods=("apple",))
    assert config.policy.w == online.DEFAULT_W
    assert config.policy.linucb.alpha == online.DEFAULT_ALPHA


def test_held_reading_is_what_makes_the_flip_at_04_possible(real_result):
    held = real_result.tables_for(replace(DEFAULT_READING, selection="held"))[1]
    repick = real_result.tables_for(replace(DEFAULT_READING, selection="per_w_task"))[1]
    for tables in (held, repick):
        t = tables[("main", "M_wt")]
        assert len(t) == 12
    t = repick[("main", "M_wt")]
    at = t[t["w_task"] == 0.4].set_index("method")["M_wt_mean"]
    assert at["LinUCB-QG"] >= at["LinUCB"] - 1e-12  # re-picking: LinUCB-QG at worst ties


def test_bitesim_paper_takes_the_original_public_format(tmp_path, monkeypatch):
    """A file in the original format (rows [features, action, loss, food, scene]) is one
    more dataset of the report."""
    import learning.cli
    from learning.bandit_data import synthetic_dataset
    from learning.cli import main

    data = synthetic_dataset(dim=8, seed=2)
    rows = np.column_stack(
        [data.contexts, data.action, ~data.success, data.food % 16, data.scene]
    ).astype(float)
    path = tmp_path / "original.npy"
    np.save(path, rows)
    monkeypatch.setattr(learning.cli, "SUBCOMMANDS", ["paper"])
    doc, out = tmp_path / "paper.md", tmp_path / "paper"
    args = ["paper", "--quick", "--no-shipped", "--real-dim", "8", "--real-seeds", "1"]
    assert main([*args, "--original", str(path), "--doc", str(doc), "--out", str(out),
                 "--workers", "1"]) == 0  # fmt: skip
    assert "| # | claim | real | original |" in doc.read_text()
    assert (out / "tables_original.csv").is_file()
