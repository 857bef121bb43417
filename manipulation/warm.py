"""Warm stations: each process builds a diagram once per kind of trial and reuses it.

A trial's station depends on its scene, its options (camera or not) and whether its food
carries a juice film (the film is a system of its own). Everything else about the piece
(shape, size, mass, contact properties, colour, pose) is loaded into a kept station by
:meth:`Station.load_food`, which gives the same trial, bit for bit, as a fresh build
(tests/test_warm.py). Dataset workers run up to 100 trials each, so they build at most a
few diagrams instead of one per trial; the online loop builds each kind once.
"""

from __future__ import annotations

from collections import OrderedDict

from pydrake.math import RigidTransform

from manipulation.foods import FoodInstance
from manipulation.scene_spec import SceneSpec
from manipulation.station import Station, StationOptions, build_station

# Every kind a run uses stays kept: 3 scenes x (film, no film) x (with the wrist camera,
# without) = 12, ~12 MB each. Fewer let a run that needs both kinds (the online loop used
# to render on one and simulate on the other) evict and rebuild stations all the time, and
# every build leaves memory Drake does not give back (RSS grew ~1.1 MB a step).
MAX_STATIONS = 12

_stations: OrderedDict[tuple, Station] = OrderedDict()


def kind_of(scene: SceneSpec, food: FoodInstance, options: StationOptions) -> tuple:
    """The kind of station a trial of ``food`` in ``scene`` needs: trials of one kind share
    a kept diagram (the scene, the options, and whether the piece carries a juice film)."""
    return (repr(scene), repr(options), options.adhesion is not None and food.wet_fraction > 0.0)


def is_kept(scene: SceneSpec, food: FoodInstance, options: StationOptions) -> bool:
    """Whether this process already keeps a station of the kind ``food`` in ``scene`` needs."""
    return kind_of(scene, food, options) in _stations


def station_for(
    scene: SceneSpec, food: FoodInstance, X_PO: RigidTransform, options: StationOptions
) -> Station:
    """A station for ``food`` at X_PO: a kept one of the same kind with the piece loaded,
    or a new build (kept for the next trial; the least recently used beyond
    :data:`MAX_STATIONS` is dropped)."""
    key = kind_of(scene, food, options)
    station = _stations.pop(key, None)
    if station is None:
        station = build_station(scene, food, X_PO, options)
    else:
        station.load_food(food, X_PO)
    _stations[key] = station
    while len(_stations) > MAX_STATIONS:
        _stations.popitem(last=False)
    return station


def num_kept() -> int:
    """How many stations this process keeps."""
    return len(_stations)


def clear() -> None:
    """Drop every kept station (the next trial of each kind builds afresh)."""
    _stations.clear()
