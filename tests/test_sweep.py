"""Every pair of food, action and scene (one seed each) runs to a labelled record in parallel.

The full grid (16 foods x 3 scenes x 6 actions = 288 trials) took 300-430 s of the suite's
~830 s on two cores, half of its CPU. Pairs are what a combination-specific failure needs
(a food that breaks only at the wall, an action only on the lettuce bed): food i takes
actions i and i + 3 in the first scene, i + 2 and i + 5 in the second, i + 4 and i + 1 in the
third, so every (food, action), (food, scene) and (scene, action) pair occurs, in 96 trials.
The shipped dataset holds every cell of the full grid 10 times."""

import pandas as pd

from manipulation.execute import REASONS
from manipulation.foods import food_names
from manipulation.parallel import TrialSpec, run_trials
from manipulation.primitives import ACTIONS
from manipulation.scene_spec import scene_names
from manipulation.sweep import summarise


def pairwise_grid() -> list[TrialSpec]:
    """Two actions per food and scene such that every pair of food, action, scene occurs."""
    specs = []
    for i, food in enumerate(food_names()):
        for j, scene in enumerate(scene_names()):
            for k in (0, 3):
                specs.append(TrialSpec(scene, food, ACTIONS[(i + 2 * j + k) % 6], 0))
    return specs


def test_the_grid_covers_every_pair():
    specs = pairwise_grid()
    foods, scenes = food_names(), scene_names()
    assert len(foods) == 16 and len(scenes) == 3 and len(specs) == 96
    for a, b, n in (("food", "action", 16 * 6), ("food", "scene", 16 * 3), ("scene", "action", 18)):
        assert len({(getattr(s, a), getattr(s, b)) for s in specs}) == n, (a, b)


def test_every_pair_of_the_grid_runs_to_a_labelled_record():
    specs = pairwise_grid()
    records = list(run_trials(specs, workers=2, progress=False))
    assert len(records) == len(specs) == 96
    assert [(r["scene"], r["food"], r["action"]) for r in records] == [
        (s.scene, s.food, s.action) for s in specs
    ]  # spec order, whatever the workers did
    for r in records:
        assert r["reason"] in REASONS, r
        assert r["success"] == (r["reason"] == "success")
    reasons = pd.Series([r["reason"] for r in records]).value_counts()
    # Divergence is detected and labelled (never a success); it must stay rare.
    diverged = [
        (r["food"], r["scene"], r["action"]) for r in records if r["reason"] == "sim_diverged"
    ]
    assert len(diverged) <= len(records) // 100, diverged
    assert reasons.get("planning_failed", 0) <= len(records) // 20, reasons
    # The validation table from these records: a row per (action, food, scene) and per
    # (action, food) pooled over scenes (each pair is in one scene here).
    table = summarise(records)
    assert len(table) == 96 + 96
    assert (table.scene == "pooled").sum() == 96
    assert table.success_rate.between(0, 1).all()
    assert (table.ci_low <= table.success_rate).all() and (
        table.success_rate <= table.ci_high
    ).all()
