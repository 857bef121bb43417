"""Observations rendered on a context kept per station against a fresh context each time.

``trial_setup.observe`` creates a diagram context per observation, so the camera's render
engine is cloned and renders its first image every time. The alternative probed here keeps
one context per station and brings it to the loaded piece in place (the visual geometry's
shape and perception role changed on the context, the plant's state reset). It prints the
time per observation both ways and which observations differ, by how many pixels
(docs/benchmarks.md, "The online loop's memory: the allocator, Python's heap, the renders").

    .venv/bin/python bench/probe_kept_render_context.py [--seeds 0,3]
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pydrake.geometry import PerceptionProperties, Role, RoleAssign  # noqa: E402

from manipulation.camera import render_rgbd  # noqa: E402
from manipulation.foods import food_names  # noqa: E402
from manipulation.kinematics import pregrasp_positions  # noqa: E402
from manipulation.scene_spec import scene_names  # noqa: E402
from manipulation.station import CameraConfig, StationOptions  # noqa: E402
from manipulation.trial_setup import observe, setup_trial, station_for  # noqa: E402


def kept_render_context(station):
    """The station's kept render context, brought to its loaded piece at the pre-grasp."""
    handles = station.handles
    context = handles.get("probe_render_context")
    if context is None:
        context = handles["probe_render_context"] = station.create_context()
    elif handles["probe_rendered_food"] is not station.food:
        sg, plant = station.scene_graph, station.plant
        sg_context = sg.GetMyMutableContextFromRoot(context)
        source = plant.get_source_id()
        visual = plant.GetVisualGeometriesForBody(station.food_body)[0]
        perception = PerceptionProperties(sg.model_inspector().GetPerceptionProperties(visual))
        sg.ChangeShape(sg_context, source, visual, station.food.shape_geometry())
        sg.RemoveRole(sg_context, source, visual, Role.kPerception)
        sg.AssignRole(sg_context, source, visual, perception, RoleAssign.kNew)
    handles["probe_rendered_food"] = station.food
    pc = station.plant.GetMyMutableContextFromRoot(context)
    station.plant.SetDefaultContext(pc)
    station.plant.SetPositions(pc, station.arm_instance, pregrasp_positions(station))
    return context


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,3")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    options = StationOptions(camera=CameraConfig())
    jobs = [(sc, f, s) for sc in scene_names() for f in food_names() for s in seeds]
    random.Random(1).shuffle(jobs)  # the kept context sees pieces in no particular order
    differ, fresh_s, kept_s = [], 0.0, 0.0
    for scene, food, seed in jobs:
        station = station_for(setup_trial(scene, food, seed), options)
        t0 = time.perf_counter()
        rgb0, depth0 = (a.copy() for a in observe(station))
        t1 = time.perf_counter()
        rgb1, depth1 = (a.copy() for a in render_rgbd(station, kept_render_context(station)))
        t2 = time.perf_counter()
        fresh_s, kept_s = fresh_s + t1 - t0, kept_s + t2 - t1
        same_depth = (depth0 == depth1) | (np.isnan(depth0) & np.isnan(depth1))
        rgb_px = int((rgb0 != rgb1).any(axis=-1).sum())
        depth_px = int((~same_depth).sum())
        if rgb_px or depth_px:
            gap = float(np.nanmax(np.abs(depth0 - depth1)))
            differ.append((scene, food, seed, rgb_px, depth_px, gap))
    n = len(jobs)
    print(f"{n} observations: fresh context {1000 * fresh_s / n:.1f} ms, kept context "
          f"{1000 * kept_s / n:.1f} ms per observation; {len(differ)} differ")  # fmt: skip
    for scene, food, seed, rgb_px, depth_px, gap in differ:
        print(f"  {scene} {food} seed {seed}: {rgb_px} RGB px, {depth_px} depth px "
              f"(largest {gap:.1e} m)")  # fmt: skip
    by_scene = {sc: sum(d[0] == sc for d in differ) for sc in scene_names()}
    print("differing, by scene:", by_scene)


if __name__ == "__main__":
    main()
