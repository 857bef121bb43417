"""bench/resimulate_shipped.py: a re-simulated trial runs with the settings it is given (here
the planner's perception error), on the stored seed (headless Drake)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from manipulation.primitives import PerceptionNoise
from tests.bench_modules import load_bench_module

ROOT = Path(__file__).resolve().parents[1]
# A shipped carrot VS-90 trial in isolation that split (`tore_off`): perception put the row
# 1.7-2.5 mm off the stick's crest line, where a 2.5 mm tine leaves too thin a ligament.
TRIAL = ("isolated/carrot/VS-90/1", "isolated", "carrot", "VS-90", 3665673754258288393)


@pytest.fixture(scope="module")
def module():
    return load_bench_module("resimulate_shipped")


def test_the_stored_trial_is_the_one_described():
    stored = pd.read_parquet(ROOT / "data" / "dataset" / "trials.parquet")
    row = stored[stored.trial_id == TRIAL[0]].iloc[0]
    assert (row.scene, row.food, row.action, int(row.seed)) == TRIAL[1:]
    assert row.reason == "tore_off"


@pytest.mark.parametrize(
    ("noise", "label"),
    [(None, (False, "tore_off")), (PerceptionNoise.none(), (True, "success"))],
    ids=["shipped", "planned-from-the-true-pose"],
)
def test_a_job_runs_with_the_perception_error_it_is_given(module, noise, label):
    job = (*TRIAL, None, None, noise)
    assert module._label(job) == (TRIAL[0], *label)
