"""bench/pitch_table.py: a paired run tabulated by pitch, ties kept as ties."""

from __future__ import annotations

import pandas as pd
import pytest

from tests.bench_modules import load_bench_module


def _module():
    return load_bench_module("pitch_table")


def _run(rows):
    return pd.DataFrame(rows, columns=["food", "action", "success", "new_success"])


def test_rates_pool_rolls_and_best_pitch_reports_ties(tmp_path):
    table = _module()
    rows = [
        ("celery", "VS-0", True, True),
        ("celery", "VS-90", False, True),
        ("celery", "TV-0", True, False),
        ("celery", "TV-90", True, False),
        ("celery", "TA-0", False, True),
        ("celery", "TA-90", False, True),
    ]
    path = tmp_path / "run.parquet"
    _run(rows).to_parquet(path)
    text = table.run_table(path, ["celery"])
    assert "5 of 6 labels moved" in text
    # stored: VS 0.5, TV 1.0, TA 0; new: VS 1.0, TV 0, TA 1.0 (a tie of VS and TA)
    assert "| celery | 0.50 -> 1.00 | 1.00 -> 0.00 | 0.00 -> 1.00 | TV -> VS/TA |" in text
    assert "TA 0.00 -> 1.00; TA - mean(VS, TV) -0.75 -> +0.50" in text


def test_a_file_without_new_labels_is_refused(tmp_path):
    path = tmp_path / "stored.parquet"
    pd.DataFrame({"food": ["apple"], "action": ["VS-0"], "success": [True]}).to_parquet(path)
    with pytest.raises(SystemExit, match="not a paired run"):
        _module().run_table(path, ["apple"])
