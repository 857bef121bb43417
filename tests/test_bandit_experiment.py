"""The whole evaluation pipeline: cells, sharing, determinism, outputs, CLI."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from learning import experiment, experiment_report, scoring
from learning.bandit_data import synthetic_dataset
from learning.cli import main
from learning.experiment import ExperimentConfig, run_experiment
from learning.experiment_report import write_outputs
from learning.readings import ALL_READINGS, SELECTIONS


@pytest.fixture(scope="module")
def data():
    return synthetic_dataset(dim=8, seed=1)


@pytest.fixture(scope="module")
def config():
    return ExperimentConfig(
        seeds=2, policy_seeds=2, alpha_extensions=0, setting_extensions=0
    ).quick()


@pytest.fixture(scope="module")
def result(data, config):
    return run_experiment(data, config, workers=1)


def test_each_cell_runs_once_and_w_task_is_not_recomputed(data, config, monkeypatch):
    calls = []
    real = experiment.run_cell
    monkeypatch.setattr(experiment, "run_cell", lambda cell: calls.append(cell) or real(cell))
    few = replace(config, w_tasks=(0.7,))
    run_experiment(data, few, workers=1)
    many_calls = len(calls)
    calls.clear()
    run_experiment(data, replace(config, w_tasks=(0.4, 0.5, 0.6, 0.7)), workers=1)
    assert len(calls) == many_calls  # more preferences, no more episodes
    n_tune = len(config.pretrain_settings) * len(config.alphas) * config.seeds
    n_eval = (
        len(config.c_values) * config.policy_seeds * config.seeds  # Exp-Decay
        + len(config.workloads) * len(config.w_values) * config.seeds
    )  # LinUCB-QG
    assert len(calls) == n_tune + n_eval  # LinUCB's evaluation episodes reuse the tuning's
    assert len({c.key() for c in calls}) == len(calls)


@pytest.mark.parametrize("selection", SELECTIONS)
def test_tables_report_the_best_setting_per_method(result, config, selection):
    reading = replace(result.config.reading, selection=selection)
    settings, tables = result.tables_for(reading)
    assert set(tables) == {(w, m) for w in config.workloads for m in ("M_wt", "M_wc")}
    for (workload, metric), table in tables.items():
        assert len(table) == len(config.w_tasks) * 3
        for _, row in table.iterrows():
            s = settings[(settings["scored_workload"] == workload)]
            pick_at = row["w_task"] if selection == "per_w_task" else reading.held_at
            pool = s[(s["w_task"] == pick_at) & (s["method"] == row["method"])]
            best = pool.loc[pool[f"{metric}_mean"].idxmax()]
            assert row["setting"] == best["setting"]
            if selection == "per_w_task":
                assert row[f"{metric}_mean"] == pytest.approx(pool[f"{metric}_mean"].max())


@pytest.mark.parametrize("reading", ALL_READINGS, ids=lambda r: r.label)
def test_weighted_metrics_use_the_readings_scale_and_kappa(result, reading):
    s, _ = result.tables_for(reading)
    w = s["w_task"]
    np.testing.assert_allclose(s["r_cl_mean"], s[f"{reading.cl_column}_mean"])
    np.testing.assert_allclose(s["M_wt_mean"], w * s["r_task_mean"] + (1 - w) * s["r_cl_mean"])
    np.testing.assert_allclose(s["M_wc_mean"], w * s["r_kappa_mean"] + (1 - w) * s["r_cl_mean"])
    ep = result.episodes.copy()
    pairs = zip(ep["method"], ep["param"], strict=True)
    ep["setting"] = [scoring.setting_label(m, p) for m, p in pairs]
    for name in ("main", "delayed"):
        e = ep[ep["scored_workload"] == name]
        kappa = e.groupby(["method", "setting"])[reading.kappa_column].mean()
        table = s[(s["scored_workload"] == name) & (s["w_task"] == 0.7)]
        for _, row in table.iterrows():
            expected = kappa[(row["method"], row["setting"])]
            assert row["r_kappa_mean"] == pytest.approx(expected)
    # the three scales: per step <= per item <= episode total in magnitude
    assert (ep["r_cl_total"] <= ep["r_cl_item"] + 1e-15).all()
    assert (ep["r_cl_item"] <= ep["r_cl_mean"] + 1e-15).all()


def test_workload_blind_methods_share_decisions_across_workload_models(result):
    ep = result.episodes
    for method in ("LinUCB", "Exp-Decay"):
        m = ep[ep["method"] == method]
        main_, delayed = m[m["scored_workload"] == "main"], m[m["scored_workload"] == "delayed"]
        np.testing.assert_array_equal(main_["r_task"].to_numpy(), delayed["r_task"].to_numpy())
        np.testing.assert_array_equal(main_["f_q"].to_numpy(), delayed["f_q"].to_numpy())
    qg = ep[ep["method"] == "LinUCB-QG"]
    assert (qg["workload"] == qg["scored_workload"]).all()


def test_same_seed_gives_bit_identical_outputs_serial_and_parallel(data, config, result, tmp_path):
    again = run_experiment(data, config, workers=2)
    pd.testing.assert_frame_equal(result.episodes, again.episodes, check_exact=True)
    for key, table in result.tables.items():
        pd.testing.assert_frame_equal(table, again.tables[key], check_exact=True)
    a, b = tmp_path / "a", tmp_path / "b"
    write_outputs(result, a, "d")
    write_outputs(again, b, "d")
    for name in ("tables.md", "settings.csv", "episodes.csv", "best_main_M_wt.csv", "tuning.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    other = run_experiment(data, replace(config, master_seed=1), workers=1)
    assert not other.episodes["r_task"].equals(result.episodes["r_task"])


def test_outputs_written(result, tmp_path):
    files = write_outputs(result, tmp_path / "out", "synthetic")
    names = {p.name for p in files}
    for needed in (
        "tables.md",
        "tuning.csv",
        "settings.csv",
        "best_delayed_M_wc.csv",
        "pareto_main_task.png",
        "pareto_delayed_kappa.png",
        "experiment.json",
    ):
        assert needed in names
    assert (tmp_path / "out" / "pareto_main_task.png").read_bytes()[:4] == b"\x89PNG"
    md = (tmp_path / "out" / "tables.md").read_text()
    assert "| w_task | Method | Setting | r_task |" in md and "(chosen)" in md
    assert experiment_report.summary_text(result).count("->") == 4


def _tuning_rows(curves: dict[float, list[float]], r_task: float = 0.5) -> list[dict]:
    """Tuning episodes: alpha -> its r_kappa per (pretraining setting, data seed) episode,
    scored under both workloads (the tuning is LinUCB's: the same under either)."""
    return [
        {"alpha": a, "pretrain": "none", "data_seed": i, "r_kappa": k, "r_task": r_task,
         "scored_workload": w}
        for w in ("main", "delayed")
        for a, ks in curves.items()
        for i, k in enumerate(ks)
    ]  # fmt: skip


def test_choose_alpha_by_argmax_maximises_mean_convergence():
    rows = [
        {"alpha": a, "pretrain": "none", "data_seed": i, "r_kappa": k, "r_task": t,
         "scored_workload": w}
        for w in ("main", "delayed")
        for i, (a, k, t) in enumerate(
            [(0.01, 0.5, 0.9), (0.1, 0.8, 0.5), (0.1, 0.6, 0.5), (0.5, 0.7, 0.4)]
        )
    ]  # fmt: skip
    assert experiment.choose_alpha(pd.DataFrame(rows), rule="argmax") == 0.1
    tie = [
        {"alpha": a, "pretrain": "none", "data_seed": 0, "r_kappa": 0.5, "r_task": 0.5,
         "scored_workload": "main"}
        for a in (0.3, 0.2)
    ]  # fmt: skip
    assert experiment.choose_alpha(pd.DataFrame(tie), rule="argmax") == 0.2


def test_paired_se_keeps_a_best_alpha_the_tuning_tells_apart():
    """0.5 beats every other alpha in every episode: it is chosen, far from the paper's 0.1."""
    curves = {0.01: [0.2, 0.3, 0.25, 0.2], 0.1: [0.3, 0.35, 0.3, 0.3], 0.5: [0.6, 0.7, 0.65, 0.6]}
    assert experiment.choose_alpha(pd.DataFrame(_tuning_rows(curves))) == 0.5


def test_paired_se_takes_the_papers_alpha_where_the_curve_is_flat():
    """The best mean (0.005) leads 0.1 by less than the paired noise: the tuning cannot
    tell them apart, and the paper's 0.1 is chosen; argmax would take 0.005."""
    curves = {
        0.005: [0.3, 0.1, 0.4, 0.2, 0.3],
        0.1: [0.2, 0.2, 0.3, 0.3, 0.2],
        0.5: [0.0, 0.0, 0.1, 0.0, 0.1],
    }
    rows = pd.DataFrame(_tuning_rows(curves))
    assert experiment.choose_alpha(rows, rule="argmax") == 0.005
    assert experiment.indistinguishable_alphas(rows, "r_kappa", 0.005) == [0.005, 0.1]
    assert experiment.choose_alpha(rows) == 0.1


def test_paired_se_without_the_papers_alpha_takes_the_nearest_close_one():
    curves = {0.01: [0.3, 0.2, 0.3], 0.3: [0.3, 0.3, 0.2], 0.5: [0.0, 0.0, 0.0]}
    # 0.01 and 0.3 tie in mean; 0.3 is nearer 0.1 on a log scale (3x against 10x).
    assert experiment.choose_alpha(pd.DataFrame(_tuning_rows(curves))) == 0.3


@pytest.mark.parametrize("rule", ["", "best", "se"])
def test_an_unknown_alpha_choice_is_named(rule):
    rows = pd.DataFrame(_tuning_rows({0.1: [0.5, 0.5]}))
    with pytest.raises(experiment.ConfigError, match="alpha_choice"):
        experiment.choose_alpha(rows, rule=rule)
    with pytest.raises(experiment.ConfigError, match="alpha_choice"):
        experiment.ExperimentConfig(alpha_choice=rule)


def test_cli_experiment_runs_and_reports_user_errors(tmp_path, capsys, monkeypatch):
    import learning.cli

    # Only this subcommand: the others' modules may not exist yet in a partial checkout.
    monkeypatch.setattr(learning.cli, "SUBCOMMANDS", ["experiment"])
    out = tmp_path / "cli"
    code = main(
        [
            "experiment",
            "--synthetic",
            "--synthetic-dim",
            "6",
            "--quick",
            "--seeds",
            "1",
            "--policy-seeds",
            "1",
            "--workers",
            "1",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    assert (out / "tables.md").is_file()
    assert "tuned alpha" in capsys.readouterr().out
    assert main(["experiment", "--contexts", str(tmp_path / "c.npy")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--trials" in err
    assert main(["experiment", "--original", str(tmp_path / "none.npy")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["experiment", "--synthetic", "--seeds", "0", "--out", str(out)]) == 2


@pytest.mark.parametrize(
    "argv, named",
    [
        (["experiment", "--synthetic", "--seed", "-1"], "--seed"),
        (["experiment", "--synthetic", "--alpha", "nan", "--workers", "2"], "alpha"),
        (["experiment", "--synthetic", "--alpha", "-1"], "alpha"),
        (["demo", "--seed", "-1"], "--seed"),
    ],
)
def test_bad_numbers_are_refused_before_any_work(argv, named, capsys, tmp_path):
    """One line naming the option, before tuning starts (a NaN alpha with 2 workers used to
    hang after tuning: the worker's error could not be pickled)."""
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and named in captured.err, captured.err
    assert "tuning" not in captured.err + captured.out
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_dual_and_primal_representations_give_the_same_tables(data, config, result):
    """The experiment's fast dual form (Gram matrix over the dataset's rows) and the primal
    LinearUCBModel make the same decisions and tables (to rounding)."""
    primal = run_experiment(data, replace(config, representation="primal"), workers=1)
    assert primal.alpha == result.alpha
    cols = ["r_task", "f_q", "r_kappa_last_first", "r_cl_item"]
    np.testing.assert_allclose(primal.episodes[cols], result.episodes[cols], atol=1e-9)
    with pytest.raises(experiment.ConfigError, match="representation"):
        ExperimentConfig(representation="kernel")


def test_every_registered_policy_runs_through_the_experiment(result, config):
    from learning.bandits import registry

    assert set(result.episodes["method"]) == set(registry.methods())
    for table in result.tables.values():
        assert list(table[table["w_task"] == 0.7]["method"]) == list(registry.methods())


def test_a_chosen_setting_on_its_grids_edge_extends_that_grid(data, config):
    """Where a querying method's chosen setting lies on its grid's top or bottom, the grid
    is extended past that edge (x2 or /2, at most setting_extensions times per edge), the
    new settings are run, and the notes say so; the same seed gives the same result."""
    extended = replace(config, setting_extensions=2)
    result = run_experiment(data, extended, workers=1)
    assert result.grids != {"Exp-Decay": config.c_values, "LinUCB-QG": config.w_values}
    for method, grid in result.grids.items():
        swept = {"Exp-Decay": config.c_values, "LinUCB-QG": config.w_values}[method]
        assert set(swept) <= set(grid) and list(grid) == sorted(grid)
        assert len(grid) - len(swept) <= 2 * extended.setting_extensions
        run = result.episodes[result.episodes["method"] == method]
        assert set(run["param"]) == set(grid)  # every extension was run
        added = sorted(set(grid) - set(swept))
        assert list(result.added_settings(method)) == added
        notes = [n for n in result.setting_notes if n.startswith(method) and "extended to" in n]
        assert sorted(float(n.rsplit(" ", 1)[1]) for n in notes) == added
    for table in result.tables.values():
        for method, param in zip(table["method"], table["param"], strict=True):
            grid = result.grids.get(method)
            edge = experiment.alpha_edge(grid, param) if grid else ""
            assert not edge or any(
                n.startswith(method) and f"still the {edge}" in n for n in result.setting_notes
            )
    again = run_experiment(data, extended, workers=2)
    pd.testing.assert_frame_equal(again.episodes, result.episodes)
    assert again.setting_notes == result.setting_notes


def test_a_one_value_grid_has_no_edge_to_extend(data, config):
    single = replace(config, c_values=(0.5,), w_values=(10.0,), setting_extensions=3)
    result = run_experiment(data, single, workers=1)
    assert result.grids == {"Exp-Decay": (0.5,), "LinUCB-QG": (10.0,)}
    assert result.setting_notes == []


@pytest.mark.parametrize("value", [-1, 1.5, True])
def test_a_bad_number_of_setting_extensions_is_named(value):
    with pytest.raises(experiment.ConfigError, match="setting_extensions"):
        ExperimentConfig(setting_extensions=value)


def test_a_flat_curve_on_an_edge_is_extended_until_the_extensions_run_out(data, config):
    """Every setting of a querying method scoring alike (a flat curve), ties go to the first
    setting in grid order, the smallest: the bottom edge every time, however the new
    settings' episodes arrive, so the grid is extended as often as allowed and a note says
    its best is still the bottom."""
    base = run_experiment(data, config, workers=1)  # the grids as given
    metrics = [c for c in base.episodes.columns if c not in experiment.Cell.__dataclass_fields__]
    metrics.remove("scored_workload")
    keys = ["method", "workload", "data_seed", "policy_seed", "scored_workload"]
    episodes = base.episodes.sort_values("param", kind="stable")
    flat = episodes.copy()
    flat[metrics] = episodes.groupby(keys, dropna=False)[metrics].transform("first")
    rows = flat.sort_values("param", ascending=False, kind="stable").to_dict("records")

    class Runner:  # a new setting's episodes score as the grid's others: still flat
        def run(self, cells, desc):
            out = []
            for cell in cells:
                like = flat[
                    (flat["method"] == cell.method)
                    & (flat["data_seed"] == cell.data_seed)
                    & (flat["policy_seed"] == cell.policy_seed)
                    & (flat["workload"] == cell.workload)
                ]
                out += (
                    like.drop_duplicates("scored_workload")
                    .assign(param=cell.param)
                    .to_dict("records")
                )
            return out

    twice = replace(config, setting_extensions=2)
    _, grids, notes = experiment.extend_settings(twice, base.alpha, Runner(), rows)
    assert grids["Exp-Decay"][:3] == (0.05, 0.1, 0.2)  # 0.2 halved twice
    assert grids["LinUCB-QG"][:3] == (2.5, 5.0, 10.0)  # 10 halved twice
    for method, param, value in (("Exp-Decay", "c", 0.05), ("LinUCB-QG", "w", 2.5)):
        assert f"{method}'s best {param} {value:g} is still the bottom" in " | ".join(notes)
