"""``bitesim report`` and learning.report on small hand-made datasets (no simulation)."""

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from learning import bandit_data, report
from learning.calibration import POOLED, compare_to_reference, load_reference
from learning.cli import main
from manipulation.dataset.store import SCHEMA_VERSION, load_dataset
from manipulation.errors import BitesimError
from manipulation.primitives import ACTIONS

ROOT = Path(__file__).resolve().parents[1]

SCENES = ("isolated", "wall", "lettuce")
FAIL_REASONS = ("missed", "slipped_off", "pushed_away")
RECORDED_FAILS = ("tore_off", "slipped_off", "pushed_away")  # failures the robot recorded


def _rows(food, scene, action, k, n, reasons=FAIL_REASONS):
    return [
        {
            "trial_id": f"{scene}/{food}/{action}/{i}",
            "food": food,
            "scene": scene,
            "action": action,
            "trial": i,
            "seed": i,
            "success": i < k,
            "reason": "success" if i < k else reasons[i % len(reasons)],
            "action_index": ACTIONS.index(action),
        }
        for i in range(n)
    ]


def robot_like_trials() -> pd.DataFrame:
    """Trials reproducing the real robot's per-scene counts, roll 90 of the roll-0-only
    foods always failing, and kiwi (not a calibration food) best with TV-0."""
    rows = []
    ref = load_reference()
    for r in ref[ref["scene"] != POOLED].itertuples():
        rows += _rows(
            r.food, r.scene, r.action, round(r.rate * r.trials), int(r.trials), RECORDED_FAILS
        )
    for food in ("banana", "lettuce", "spinach"):
        for scene in SCENES:
            for action in ("VS-90", "TV-90", "TA-90"):
                rows += _rows(food, scene, action, 0, 4)
    for scene in SCENES:
        for action in ACTIONS:
            rows += _rows("kiwi", scene, action, 4 if action == "TV-0" else 1, 5)
    return pd.DataFrame(rows)


def write_dataset(root, trials: pd.DataFrame):
    """A dataset directory as `bitesim dataset` leaves it (table + manifest; no images)."""
    root.mkdir(parents=True, exist_ok=True)
    trials.to_parquet(root / "trials.parquet", index=False)
    manifest = {
        "schema_version": SCHEMA_VERSION,
        "master_seed": 7,
        "code_version": "test",
        "n_trials": len(trials),
        "n_success": int(trials["success"].sum()),
    }
    (root / "manifest.json").write_text(json.dumps(manifest))
    return root


@pytest.fixture(scope="module")
def robot_like(tmp_path_factory):
    return write_dataset(tmp_path_factory.mktemp("ds") / "robot_like", robot_like_trials())


# --------------------------------------------------------------------- intervals
def test_wilson_interval_contains_the_rate_and_shrinks_with_n():
    for rate in (0.0, 0.1, 0.5, 0.9, 1.0):
        widths = []
        for n in (1, 5, 10, 30, 100, 1000):
            k = round(rate * n)
            lo, hi = report.wilson_interval(k, n)
            assert 0 <= lo <= k / n <= hi <= 1
            widths.append(hi - lo)
        assert all(a > b for a, b in zip(widths, widths[1:], strict=False))
    # Known values (Wilson 1927 score interval, z = 1.96).
    lo, hi = report.wilson_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    lo, hi = report.wilson_interval(0, 10)
    assert (lo, hi) == pytest.approx((0.0, 0.2775), abs=1e-4)
    lo, hi = report.wilson_interval(np.array([3, 0]), np.array([3, 0]))
    assert lo[0] == pytest.approx(0.4385, abs=1e-4) and hi[0] == 1.0
    assert np.isnan(lo[1]) and np.isnan(hi[1])


def test_wilson_interval_agrees_with_the_formula_on_the_shipped_table():
    """scipy's Wilson interval equals the score-interval formula (Wilson 1927) on every cell
    of the shipped dataset's success table."""
    trials = pd.read_parquet(ROOT / "data" / "dataset" / "trials.parquet")
    cells = trials.groupby(["food", "scene", "action"])["success"].agg(["sum", "count"])
    k, n = cells["sum"].to_numpy(float), cells["count"].to_numpy(float)
    lo, hi = report.wilson_interval(k, n)
    z = report.Z95
    p, z2n = k / n, z * z / n
    centre = (p + z2n / 2) / (1 + z2n)
    half = z / (1 + z2n) * np.sqrt(p * (1 - p) / n + z2n / (4 * n))
    np.testing.assert_allclose(lo, np.clip(centre - half, 0, 1), atol=1e-12)
    np.testing.assert_allclose(hi, np.clip(centre + half, 0, 1), atol=1e-12)


# --------------------------------------------------------------------- tables
def test_success_table_counts_pooled_rows_and_intervals():
    trials = pd.DataFrame(
        _rows("apple", "isolated", "VS-0", 3, 4)
        + _rows("apple", "wall", "VS-0", 1, 6)
        + _rows("apple", "wall", "TA-90", 0, 2)
    )
    table = report.success_table(trials).set_index(["food", "scene", "action"])
    assert table.loc[("apple", "isolated", "VS-0"), "rate"] == 0.75
    pooled = table.loc[("apple", POOLED, "VS-0")]
    assert (pooled["trials"], pooled["successes"], pooled["rate"]) == (10, 4, 0.4)
    assert pooled["ci_low"] < 0.4 < pooled["ci_high"]
    assert ("apple", "isolated", "TA-90") not in table.index  # no trials: no row
    assert (
        list(table.index.get_level_values("scene")) == ["isolated", "wall", "wall"] + [POOLED] * 2
    )


def test_failure_table_counts_reasons_per_food_and_action():
    trials = pd.DataFrame(
        _rows("apple", "isolated", "VS-0", 1, 7) + _rows("apple", "wall", "VS-0", 0, 2)
    )
    fails = report.failure_table(trials).set_index(["food", "action"]).loc[("apple", "VS-0")]
    assert (fails["trials"], fails["failures"]) == (9, 8)
    # i = 1..6 at isolated and 0..1 at wall cycle through missed/slipped_off/pushed_away.
    assert (fails["missed"], fails["slipped_off"], fails["pushed_away"]) == (3, 3, 2)
    assert fails["tore_off"] == 0


@pytest.mark.parametrize("as_json", [True, False])
def test_failure_table_tells_a_split_at_entry_from_a_tine_cut_out(as_json):
    split = [{"kind": "puncture", "tine": "tine_0"}, {"kind": "split", "tine": "tine_0"}]
    cut_out = [{"kind": "puncture", "tine": "tine_0"}, {"kind": "tore_off", "tine": "tine_0"}]
    rows = _rows("grape", "isolated", "TV-0", 1, 4)
    for row, events, reason in zip(
        rows,
        ([], split, split, cut_out),
        ("success", "tore_off", "tore_off", "tore_off"),
        strict=True,
    ):
        row["reason"], row["events"] = reason, json.dumps(events) if as_json else events
    rows[0]["events"] = json.dumps(split) if as_json else split  # a success may split a tine
    fails = report.failure_table(pd.DataFrame(rows)).set_index(["food", "action"])
    cell = fails.loc[("grape", "TV-0")]
    assert (cell["failures"], cell["tore_off"], cell["tore_off_split"]) == (3, 3, 2)
    columns = list(fails.columns)
    assert columns.index("tore_off_split") == columns.index("tore_off") + 1
    without = report.failure_table(pd.DataFrame(rows).drop(columns="events"))
    assert "tore_off_split" not in without.columns


def test_the_calibration_leaves_out_the_trials_the_robot_did_not_record():
    """A trial with no plan or in which no tine touched the piece was never a label of the
    real data collection: the comparison leaves it out, the success table keeps it."""
    trials = robot_like_trials()
    extra = pd.DataFrame(
        _rows("apple", "isolated", "VS-0", 0, 2, ("missed",))
        + _rows("apple", "isolated", "VS-0", 0, 1, ("planning_failed",))
    ).assign(trial=lambda d: d["trial"] + 100, trial_id=lambda d: d["trial_id"] + "x")
    with_extra = pd.concat([trials, extra], ignore_index=True)
    table = report.calibration_table(with_extra)
    assert table.equals(report.calibration_table(trials))
    kept = table.set_index(["food", "scene", "action"])
    assert kept.loc[("apple", "isolated", "VS-0"), "trials"] == 10  # the robot's own 10
    shown = report.success_table(with_extra).set_index(["food", "scene", "action"])
    assert shown.loc[("apple", "isolated", "VS-0"), "trials"] == 13
    assert compare_to_reference(table).pooled.spearman == pytest.approx(1.0)
    with pytest.raises(BitesimError, match="missed"):
        report.calibration_table(extra)


def test_best_actions_and_split_agree_with_bandit_data(robot_like):
    data = load_dataset(robot_like)
    rep = report.build_report(data)
    bd = bandit_data.from_trials(data.trials, np.zeros((len(data.trials), 1)))
    best = rep.best.set_index("food")
    expected = {bd.food_names[f]: ACTIONS[a] for f, a in enumerate(bd.best_actions())}
    assert best["best_action"].to_dict() == expected
    dp, dv = bd.split()
    assert rep.split.pretrain == tuple(bd.food_names[f] for f in dp)
    assert rep.split.validation == tuple(bd.food_names[f] for f in dv)
    assert rep.split.pretrain == ("banana", "grape", "kiwi", "spinach")
    assert rep.split.error is None


def test_calibration_of_a_robot_like_dataset_passes(robot_like):
    rep = report.build_report(load_dataset(robot_like))
    cal = rep.calibration
    assert cal.n_agree == 10 and cal.passed
    assert cal.pooled.spearman > 0.99 and cal.pooled.mae < 0.002
    assert cal.per_scene.spearman > 0.99 and cal.per_scene.n_missing == 0
    assert set(cal.pitch_foods["TV"]) == {"grape", "kiwi", "spinach"}
    assert len(rep.leverage.cells) == cal.pooled.n_cells  # every compared cell, ranked
    assert "the cells the pooled Spearman hangs on" in report.summary_text(rep)


def test_split_unavailable_on_a_partial_grid_is_reported_not_raised(tmp_path):
    root = write_dataset(tmp_path / "partial", pd.DataFrame(_rows("carrot", "wall", "VS-0", 1, 2)))
    rep = report.build_report(load_dataset(root))
    assert rep.split.error and "no trials of action" in rep.split.error
    assert "no D_p/D_v split" in report.summary_text(rep)
    assert rep.spread is None  # one pooled cell: no Spearman, so no spread either
    assert "sampling spread" not in report.summary_text(rep)
    assert rep.limits is None and "what the real table allows" not in report.summary_text(rep)
    assert rep.leverage is None and "hangs on" not in report.summary_text(rep)


# --------------------------------------------------------------------- CLI
def test_cli_report_writes_files_json_and_prints_the_comparison(robot_like, tmp_path, capsys):
    out, js = tmp_path / "out", tmp_path / "j" / "pooled.json"
    assert main(["report", "--dataset", str(robot_like), "--out", str(out), "--json", str(js)]) == 0
    text = capsys.readouterr().out
    assert "pooled success rate per food x action" in text
    assert "D_p (best pitch TA or TV, pretraining): banana, grape, kiwi, spinach" in text
    assert "[PASS] pooled Spearman >= 0.8" in text
    assert "[PASS] best pitch agrees for >= 8 of 10 calibration foods, a tie not counted: 10" in (
        text
    )
    assert "[PASS] VS, TV, TA each the best pitch of >= 1 food" in text
    assert str(js) in text
    pooled = json.loads(js.read_text())
    assert set(pooled) == {*load_reference()["food"], "kiwi"}
    assert list(pooled["kiwi"]) == list(ACTIONS)
    assert pooled["apple"]["VS-90"] == 1.0 and pooled["kiwi"]["TV-0"] == 0.8
    assert pooled["strawberry"]["VS-0"] == pytest.approx(30 / 35)
    assert all(isinstance(v, float) for rates in pooled.values() for v in rates.values())
    for name in ("success_rates.csv", "failures.csv", "best_actions.csv", "report.md"):
        assert (out / name).stat().st_size > 0
    for name in ("success_heatmap.png", "calibration_heatmap.png", "scene_effects.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The robot's own per-scene counts: every scene effect is the real one.
    assert "wall - isolated: Spearman 1.000, Pearson 1.000 over 51 cells" in text
    assert "lettuce - isolated: Spearman 1.000" in text
    effects = pd.read_csv(out / "scene_effects.csv")
    assert list(effects.columns) == ["scene", "food", "action", "sim_effect", "real_effect"]
    assert len(effects) == 102 and np.allclose(
        effects["sim_effect"], effects["real_effect"], atol=0.01
    )
    table = pd.read_csv(out / "success_rates.csv")
    assert {"food", "scene", "action", "trials", "successes", "rate", "ci_low", "ci_high"} <= set(
        table.columns
    )
    assert "## Failure reasons" in (out / "report.md").read_text()
    spread = re.search(r"pooled Spearman's sampling spread: sd (\S+), 95% \[(\S+), (\S+)\]", text)
    assert spread and 0 < float(spread[1]) and float(spread[2]) < float(spread[3]) <= 1.0
    assert spread[0] in (out / "report.md").read_text()
    ceiling = re.search(r"the real rates, sampled at these trials: pooled Spearman (\S+) ", text)
    assert ceiling and 0.9 < float(ceiling[1]) <= 1.0
    assert ceiling[0] in (out / "report.md").read_text()
    assert "3 of 15 differ beyond binomial noise" in text  # the reference's, whatever the sim
    assert "trials left out of the comparison: they ended planning_failed or missed" in text


def test_cli_report_all_trials_compares_every_trial(robot_like, tmp_path, capsys):
    argv = ["report", "--dataset", str(robot_like), "--out", str(tmp_path), "--all-trials"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "every trial compared with the real robot" in text
    assert "left out of the comparison" not in text


def _kiwi_reference(path: Path, pooled: bool = True) -> Path:
    """A real-robot table of kiwi alone, at the robot-like dataset's own kiwi rates."""
    rows = [
        (scene, action, (4 if action == "TV-0" else 1) / 5, 5)
        for scene in SCENES
        for action in ACTIONS
    ]
    if pooled:
        rows += [(POOLED, action, (4 if action == "TV-0" else 1) / 5, 15) for action in ACTIONS]
    frame = pd.DataFrame(rows, columns=["scene", "action", "rate", "trials"]).assign(food="kiwi")
    frame[["food", "scene", "action", "rate", "trials"]].to_csv(path, index=False)
    return path


def test_cli_report_compares_with_another_reference_and_leaves_the_targets(
    robot_like, tmp_path, capsys
):
    """Foods whose real rates are not shipped (the hold-out set) are compared by the same
    code, from their own table; the calibration set's targets are not applied to them."""
    ref = _kiwi_reference(tmp_path / "kiwi.csv")
    argv = ["report", "--dataset", str(robot_like), "--out", str(tmp_path / "o")]
    assert main([*argv, "--reference", str(ref)]) == 0
    text = capsys.readouterr().out
    assert f"calibration against the real robot ({ref}; 1 foods)" in text
    assert re.search(r"pooled cells: +Spearman 1\.000, MAE \S+ over 6 cells", text)
    assert "kiwi           real TV (TV-0), sim TV (TV-0): agree" in text
    assert "targets: not checked" in text and "[PASS]" not in text and "[FAIL]" not in text
    assert "the real rates agree for 1 of 1 [1, 1];" in text and "% of redraws" not in text
    cells = pd.read_csv(tmp_path / "o" / "calibration_cells.csv")
    assert set(cells["food"]) == {"kiwi"}


@pytest.mark.parametrize(
    "write, expect",
    [
        (lambda p: _kiwi_reference(p, pooled=False), "no rows of scene 'pooled'"),
        (lambda p: p.write_text("food,scene,action,rate\nkiwi,pooled,VS-0,0.5\n"), "trials"),
        (
            lambda p: p.write_text("food,scene,action,rate,trials\nkiwi,pooled,XX-0,0.5,5\n"),
            "unknown action",
        ),  # fmt: skip
        (lambda p: None, "reference success table missing"),
    ],
)
def test_cli_a_bad_reference_is_a_one_line_error(robot_like, tmp_path, capsys, write, expect):
    ref = tmp_path / "ref.csv"
    write(ref)
    argv = ["report", "--dataset", str(robot_like), "--out", str(tmp_path / "o")]
    assert main([*argv, "--reference", str(ref)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bitesim report: error: ") and expect in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing written for a run that cannot compare


def test_cli_missing_dataset_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    assert main(["report", "--dataset", str(tmp_path / "nope"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bitesim report: error: --dataset") and "no such directory" in err
    assert err.count("\n") == 1 and "Traceback" not in err

    (tmp_path / "empty").mkdir()
    assert main(["report", "--dataset", str(tmp_path / "empty"), "--out", str(tmp_path)]) == 2
    assert "not a dataset" in capsys.readouterr().err

    monkeypatch.setattr(report, "SHIPPED_DATASET", tmp_path / "data" / "dataset")
    assert main(["report", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "no shipped dataset" in err and "bitesim dataset --out data/dataset" in err
    assert not (tmp_path / "o").exists()


def test_shipped_dataset_is_resolved_from_the_repository_not_the_cwd():
    assert report.SHIPPED_DATASET.is_absolute()
    assert report.SHIPPED_DATASET.parent.parent == report.Path(report.__file__).parents[1]


def test_the_split_marks_the_foods_whose_best_rate_pitches_tie():
    wins = {"tied": {"VS-0": 6, "TA-90": 6}, "ta": {"TA-0": 6}, "vs": {"VS-90": 6}}
    rows = [
        {"food": f, "scene": "isolated", "action": a, "success": i < w.get(a, 0),
         "reason": "success" if i < w.get(a, 0) else "tore_off"}
        for f, w in wins.items() for a in ACTIONS for i in range(10)
    ]  # fmt: skip
    split = report.split_foods(pd.DataFrame(rows))
    assert split.pretrain == ("ta",) and set(split.validation) == {"tied", "vs"}
    assert split.tied == {"tied": "VS/TA"}
