"""Simulated acquisitions: labels from the physics, determinism, every failure reason."""

import dataclasses

import numpy as np
import pytest

from manipulation.execute import REASONS, run_trial
from manipulation.foods import get_food, sample_food
from manipulation.seeding import stream


def _piece(name: str, seed: int, **changes):
    return dataclasses.replace(sample_food(get_food(name), stream(seed, "food_params")), **changes)


def _without_wall_times(record: dict) -> dict:
    return {k: v for k, v in record.items() if not k.startswith("wall_") and k != "plan"} | {
        "plan": {
            k: v
            for k, v in record["plan"].items()
            if k not in ("timing_s", "plan_time_s", "ik_solve_time_s")
        }
    }


def test_same_seed_same_record_bit_for_bit():
    a = run_trial("wall", "strawberry", "TV-90", 5).as_dict()
    b = run_trial("wall", "strawberry", "TV-90", 5).as_dict()
    assert _without_wall_times(a) == _without_wall_times(b)
    c = run_trial("wall", "strawberry", "TV-90", 6).as_dict()
    assert c["X_WO_true"] != a["X_WO_true"]


def test_firm_food_with_vertical_skewer_succeeds_in_most_seeds():
    records = [run_trial("isolated", "apple", "VS-90", seed) for seed in range(10)]
    assert sum(r.success for r in records) >= 7, [r.reason for r in records]
    for r in records:
        if r.success:
            assert r.tines_punctured >= 2 and r.insert_depth_mm > 3.0
            assert r.final_height_mm > 30.0


def test_missed_when_perception_is_far_off():
    """The planner aims 5 cm beside the food: no tine ever touches it."""
    from manipulation.foods import nominal_food
    from manipulation.scene_spec import load_scene, sample_food_pose

    piece = nominal_food(get_food("apple"))
    X_PO = sample_food_pose(load_scene("isolated"), piece, stream(2, "food_pose"))
    from pydrake.math import RigidTransform

    X_WP = RigidTransform([0.0, -0.40, 0.010])  # the plate pose of the shipped scenes
    X_WO = X_WP @ X_PO
    X_est = RigidTransform(X_WO.rotation(), X_WO.translation() + np.array([0.05, 0.0, 0.0]))
    record = run_trial("isolated", "apple", "VS-0", 2, food_instance=piece, X_WO_est=X_est)
    assert record.reason == "missed", record.summary()
    assert record.tines_punctured == 0 and record.peak_force_n == 0.0


def test_pushed_away_hard_round_food_approached_at_an_angle():
    record = run_trial("isolated", "grape", "TA-0", 3)
    assert record.reason == "pushed_away", record.summary()
    assert record.peak_force_n > 0.0 and record.tines_punctured == 0


def test_slipped_off_when_the_flesh_cannot_hold_the_weight():
    """A banana slice whose flesh holds a tine with only 20 Pa slides off in the lift."""
    piece = _piece("banana", 0, shear_strength_pa=20.0)
    record = run_trial("isolated", "banana", "VS-0", 0, food_instance=piece)
    assert record.reason == "slipped_off", record.summary()
    assert record.tines_punctured > 0
    assert any(e["kind"] == "slipped_off" for e in record.events)


def test_tore_off_when_a_tilted_fork_cuts_through_weak_flesh():
    """Strong along the tines (no slip) but 1 kPa across them: the tilted tines cut out."""
    piece = _piece("banana", 3, tear_strength_pa=1000.0, shear_strength_pa=20000.0)
    record = run_trial("isolated", "banana", "TV-0", 3, food_instance=piece)
    assert record.reason == "tore_off", record.summary()
    assert any(e["kind"] == "tore_off" for e in record.events)


def test_tines_across_a_carrot_stick_split_it():
    """Elongated food: with the tine row across the stick (roll 0) the tines enter near its
    curved sides, and every failure is the piece split off the tines.

    This test also asserted that along the stick (roll 90) more of 4 trials succeed. In the
    isolated scene the simulator does not separate the two rolls: on seeds 0-9, roll 0
    succeeds 5 times and roll 90 4 times (2 with the well as a plane, 2026-12-21), and
    roll 90 fails by splits too. Seeds 0-3 had happened to give 1 against 3. The pooled
    table separates them (VS-0 3 of 30, VS-90 9 of 30; docs/calibration_results.md)."""
    across = [run_trial("isolated", "carrot", "VS-0", seed) for seed in range(4)]
    failed = [r for r in across if not r.success]
    assert failed, [r.reason for r in across]
    assert all(r.reason == "tore_off" for r in failed), [r.reason for r in across]
    assert all(any(e["kind"] == "split" for e in r.events) for r in failed)


def test_a_tine_at_the_centre_of_a_wide_slice_does_not_split_it():
    """The same mechanism leaves a firm food alone where there is tissue around the tines:
    every tine of a vertical skewer along an apple slice holds."""
    record = run_trial("isolated", "apple", "VS-90", 0)
    assert record.success and not any(e["kind"] == "split" for e in record.events)


def test_planning_failed_is_a_record_not_an_exception():
    from pydrake.math import RigidTransform

    record = run_trial(
        "isolated", "carrot", "VS-90", 0, X_WO_est=RigidTransform([1.5, 0.0, 0.02])
    )  # far out of reach
    assert record.reason == "planning_failed" and not record.success
    assert record.plan["stage"] and record.plan["constraint"]
    assert record.sim_time_s == 0.0


def test_sim_diverged_is_detected_and_never_a_success(monkeypatch):
    """A pathological leaf (10 kg/m^3, no contact relaxation) makes SAP blow up once the
    fork presses on it; the run stops there and the label is a failure."""
    from manipulation.monitor import AcquisitionMonitor

    piece = _piece("lettuce", 1, relaxation_time_s=0.0, density_kg_m3=10.0)
    record = run_trial("wall", "lettuce", "VS-0", 1, food_instance=piece)
    assert record.reason == "sim_diverged" and not record.success
    # The normal leaf's trial run to its end (it fails too, and would end once settled).
    monkeypatch.setattr(AcquisitionMonitor, "failure_settled", lambda self, t, pc: False)
    normal = run_trial("wall", "lettuce", "VS-0", 1)
    assert record.sim_time_s < normal.sim_time_s - 0.5  # stopped, not run to the end


def test_a_fork_stopped_by_the_rim_is_blocked_not_missed():
    """A shipped wall trial whose fork lands on the rim (bench/probe_fork_rim.py: ~100 N on
    it, no tine on the grape) is a failure the robot recorded: ``blocked``. The same plan
    beside a piece in isolation, where the fork meets nothing, stays ``missed``."""
    record = run_trial("wall", "grape", "VS-0", 2692855026294410451)
    assert record.reason == "blocked" and record.tines_punctured == 0, record.summary()
    assert record.peak_force_n == 0.0  # no tine touched the grape


def test_the_reasons_are_the_documented_set():
    """REASONS (what the monitor and the runner can return) is exactly the set of labels
    docs/physics.md documents: success and the failures its Labels section names."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "physics.md").read_text()
    section = text.split("### Labels", 1)[1].split("\n### ", 1)[0]
    documented = set(re.findall(r"`([a-z_]+)`", section.split("Otherwise:", 1)[1]))
    assert set(REASONS) == {"success"} | documented, (REASONS, documented)


@pytest.mark.parametrize("action", ["VS-0", "VS-90", "TV-0", "TV-90", "TA-0", "TA-90"])
def test_every_action_gives_a_labelled_record(action):
    record = run_trial("lettuce", "strawberry", action, 1)
    assert record.reason in REASONS
    assert record.success == (record.reason == "success")
    assert np.isfinite(record.peak_force_n)


def test_a_settled_failure_ends_early_with_the_same_outcome(monkeypatch):
    """A trial whose failure is settled (no tine in the food, the food at rest on the plate,
    every tip out of its reach while the fork rises) is not simulated to the end: its
    label, reason, events and forces are those of the whole trial."""
    from manipulation.monitor import AcquisitionMonitor

    early = run_trial("isolated", "banana", "VS-0", 0).as_dict()
    monkeypatch.setattr(AcquisitionMonitor, "failure_settled", lambda self, t, pc: False)
    whole = run_trial("isolated", "banana", "VS-0", 0).as_dict()
    assert not whole["success"] and whole["reason"] == "slipped_off"
    assert early["sim_time_s"] < whole["sim_time_s"] - 0.5
    measured_later = ("sim_time_s", "final_height_mm")
    a, b = _without_wall_times(early), _without_wall_times(whole)
    assert {k: v for k, v in a.items() if k not in measured_later} == {
        k: v for k, v in b.items() if k not in measured_later
    }
    assert early["final_height_mm"] == pytest.approx(whole["final_height_mm"], abs=0.5)


@pytest.mark.parametrize(
    "scene, food, action", [("isolated", "apple", "TA-0"), ("lettuce", "spinach", "VS-90")]
)
def test_the_skewer_skips_only_steps_in_which_no_tine_touches_the_food(
    monkeypatch, scene, food, action
):
    """When ``clear_of_food`` lets a step skip the mechanics, every tine's contact force on
    the food is exactly zero: the skipped step would have changed nothing."""
    from manipulation.skewer import SkewerModel

    clear_of_food = SkewerModel.clear_of_food
    seen = {True: 0, False: 0}

    def checked(self, plant_context):
        clear = clear_of_food(self, plant_context)
        if clear:
            forces = self.tine_forces_on_food(plant_context)
            assert all(not f.any() for f in forces), forces
        seen[clear] += 1
        return clear

    monkeypatch.setattr(SkewerModel, "clear_of_food", checked)
    record = run_trial(scene, food, action, 2)
    assert record.tines_punctured or record.events  # the tines did reach the food
    assert seen[True] > 50 and seen[False] > 50, seen
