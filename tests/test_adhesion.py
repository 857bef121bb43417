"""The juice film (manipulation/adhesion.py): its pull from the contact patch, and what it
does to a soft, wet slice - a vertical fork slides out, an edge lift peels it off."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from manipulation.adhesion import SUPPORT_WET_FRACTION, AdhesionConfig
from manipulation.execute import run_trial
from manipulation.foods import get_food, sample_food
from manipulation.scene_spec import load_scene, sample_food_pose
from manipulation.seeding import stream
from manipulation.station import StationOptions, build_station


def _piece(name: str, seed: int, **changes):
    return dataclasses.replace(sample_food(get_food(name), stream(seed, "food_params")), **changes)


def _resting_pull(scene: str, piece) -> np.ndarray:
    spec = load_scene(scene)
    X_PO = sample_food_pose(spec, piece, stream(0, "food_pose"))
    station = build_station(spec, piece, X_PO, StationOptions(camera=None))
    assert station.adhesion is not None
    context = station.create_context()
    simulator = Simulator(station.diagram, context)
    simulator.AdvanceTo(0.2)
    return station.adhesion.force_W(station.adhesion.GetMyContextFromRoot(context))


def test_film_pressure_is_laplace_pressure():
    assert AdhesionConfig().film_pressure_pa == pytest.approx(2 * 0.072 / 100e-6)


@pytest.mark.parametrize("scene", ["isolated", "lettuce"])
def test_a_resting_slice_is_pulled_down_by_its_wetted_face(scene):
    piece = _piece("banana", 0)
    radius, _ = piece.dims_m
    pull = _resting_pull(scene, piece)
    support = SUPPORT_WET_FRACTION["bed" if scene == "lettuce" else "plate"]
    expected = AdhesionConfig().film_pressure_pa * piece.wet_fraction * support * np.pi * radius**2
    assert pull[:2] == pytest.approx([0.0, 0.0], abs=1e-9)
    # The patch is the slice's flat face (a 20-sided prism: 98% of the circle's area).
    assert -pull[2] == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize("food", ["grape", "cherry_tomato", "spinach", "broccoli"])
def test_dry_skins_florets_and_leaves_have_no_film(food):
    piece = _piece(food, 0)
    assert piece.wet_fraction == 0.0
    spec = load_scene("isolated")
    station = build_station(
        spec, piece, sample_food_pose(spec, piece, stream(0, "food_pose")),
        StationOptions(camera=None),
    )  # fmt: skip
    assert station.adhesion is None


def test_a_vertical_fork_slides_out_of_a_wet_soft_slice_but_not_a_dry_one():
    """Pulling the whole film off at once takes more than soft flesh holds on the tines."""
    wet = run_trial("isolated", "banana", "VS-0", 0)
    assert wet.reason == "slipped_off" and wet.tines_punctured > 0, wet.summary()
    dry = run_trial(
        "isolated", "banana", "VS-0", 0, food_instance=_piece("banana", 0, wet_fraction=0.0)
    )
    assert dry.success, dry.summary()


def test_an_angled_fork_peels_the_same_slice_off():
    """TA enters off centre and lifts the slice by one edge: the film lets go as it tilts."""
    record = run_trial("isolated", "banana", "TA-0", 1)
    assert record.success, record.summary()
