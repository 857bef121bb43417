"""A food resting on the plate with the arm holding its ready pose: the scene's smoke run.

Used by ``bitesim smoke``, the headless physics tests and bench/bench_scene.py, so all
three measure the same thing.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np
from pydrake.systems.analysis import Simulator

from manipulation.contacts import contact_pairs, touching
from manipulation.station import StationOptions
from manipulation.trial_setup import setup_trial, station_for


@dataclass(frozen=True)
class RestReport:
    """What a rest run measured."""

    scene: str
    food: str
    seed: int
    build_time_s: float
    sim_time_s: float
    simulated_s: float
    settle_drift_mm: float  # food motion over the last ``window_s``
    min_clearance_mm: float  # lowest point of the food above the surface it rests on
    max_rise_mm: float  # how far the food's lowest point rose above its start, worst
    tip_error_mm: float  # tine tip distance from its ready position, worst over the run
    food_touches_plate: bool  # a hydroelastic surface between food and plate (or bed)
    contacts: tuple[str, ...]

    def as_dict(self) -> dict:
        """Plain-data form for JSON output."""
        return asdict(self)


def _lowest_z(X_WO, points_O) -> float:
    """World height of the lowest of the food's surface points at pose X_WO."""
    return float(np.min((X_WO.rotation().matrix() @ points_O.T)[2] + X_WO.translation()[2]))


def simulate_rest(
    scene_name: str,
    food_name: str,
    seed: int = 0,
    duration_s: float = 1.5,
    window_s: float = 0.5,
    camera: bool = False,
) -> RestReport:
    """Build the scene with the food, simulate ``duration_s`` s and report settling."""
    setup = setup_trial(scene_name, food_name, seed)
    scene, food = setup.scene, setup.piece
    t0 = time.perf_counter()
    options = StationOptions() if camera else StationOptions(camera=None)
    station = station_for(setup, options, fresh=True)  # a fresh build: its time is reported
    build_time = time.perf_counter() - t0

    context = station.create_context()
    plant_context = station.plant.GetMyContextFromRoot(context)
    simulator = Simulator(station.diagram, context)
    tip = station.tine_tip_frame()
    p_WT_ready = tip.CalcPoseInWorld(plant_context).translation().copy()
    surface_z = station.support_height_m()
    points_O = food.surface_points()

    t0 = time.perf_counter()
    simulator.Initialize()
    tip_error = 0.0
    min_clearance = np.inf
    p_start = None
    lowest_start = _lowest_z(station.food_body.EvalPoseInWorld(plant_context), points_O)
    max_rise = 0.0
    n_steps = max(1, int(round(duration_s / 0.05)))
    for k in range(1, n_steps + 1):
        t = duration_s * k / n_steps
        simulator.AdvanceTo(t)
        X_WO = station.food_body.EvalPoseInWorld(plant_context)
        p_WT = tip.CalcPoseInWorld(plant_context).translation()
        tip_error = max(tip_error, float(np.linalg.norm(p_WT - p_WT_ready)))
        lowest = _lowest_z(X_WO, points_O)
        max_rise = max(max_rise, lowest - lowest_start)
        if t >= duration_s - window_s - 1e-9:
            min_clearance = min(min_clearance, lowest - surface_z)
            if p_start is None:
                p_start = X_WO.translation().copy()
    sim_time = time.perf_counter() - t0
    drift = float(np.linalg.norm(X_WO.translation() - p_start))
    pairs = contact_pairs(station.plant, station.scene_graph, plant_context)
    support = "bed" if scene.bed is not None else "plate"
    on_support = touching(pairs, "food", support, kind="hydroelastic")
    return RestReport(
        scene=scene.name,
        food=food.name,
        seed=seed,
        build_time_s=build_time,
        sim_time_s=sim_time,
        simulated_s=duration_s,
        settle_drift_mm=1000 * drift,
        min_clearance_mm=1000 * float(min_clearance),
        max_rise_mm=1000 * max_rise,
        tip_error_mm=1000 * tip_error,
        food_touches_plate=on_support,
        contacts=tuple(sorted({f"{p.a}|{p.b}|{p.kind}" for p in pairs})),
    )
