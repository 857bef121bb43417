"""Observations rendered on a context kept per station against a fresh context each time.

Before 2a19a7a, ``trial_setup.observe`` created a diagram context per observation, so the
camera's render engine was cloned and rendered its first image every time. It now renders on
``Station.render_context()``: one context per station, brought to each loaded piece in
place (the food's visual shape and perception role set on the context at every call, so the
food is always drawn last; the plant's state reset), first after each load.

Since the render engine is handed from SceneGraph's model to the kept context (the first
context without a renderer does it, ``Station.create_context``), the fresh way's context
gets an engine of its own, added to the context, no longer a clone of the model's.

Each way runs in a process of its own, on the same observations in the same shuffled order.
This matters because on a wall station the first render after a load differs by ulps from
later ones (docs/benchmarks.md, "The grid against the issue's code"). The script prints the
time per observation each way, and which observations differ and by how many pixels.

    .venv/bin/python bench/probe_kept_render_context.py [--seeds 0,3] [--scenes wall ...]
"""

from __future__ import annotations

import argparse
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def jobs(scenes, seeds):
    """The observations, shuffled: a kept context sees pieces in no particular order."""
    from manipulation.foods import food_names

    out = [(sc, f, s) for sc in scenes for f in food_names() for s in seeds]
    random.Random(1).shuffle(out)
    return out


def render_all(way: str, scenes, seeds, out: Path) -> None:
    """Render every observation one way; save the images and the seconds per observation."""
    from manipulation.camera import render_rgbd
    from manipulation.kinematics import pregrasp_positions
    from manipulation.station import CameraConfig, StationOptions
    from manipulation.trial_setup import observe, setup_trial, station_for

    options = StationOptions(camera=CameraConfig())
    images, seconds = {}, 0.0
    for scene, food, seed in jobs(scenes, seeds):
        station = station_for(setup_trial(scene, food, seed), options)  # the load
        tic = time.perf_counter()
        if way == "fresh":  # a new context per observation (as before 2a19a7a; its own engine)
            context = station.create_context()
            pc = station.plant.GetMyMutableContextFromRoot(context)
            station.plant.SetPositions(pc, station.arm_instance, pregrasp_positions(station))
            rgb, depth = render_rgbd(station, context)
        else:  # the station's kept render context (Station.render_context)
            rgb, depth = observe(station)
        seconds += time.perf_counter() - tic
        images[f"{scene}/{food}/{seed}/rgb"], images[f"{scene}/{food}/{seed}/depth"] = rgb, depth
    np.savez(out, seconds=np.array(seconds), **images)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,3")
    ap.add_argument("--scenes", nargs="+", default=["isolated", "wall", "lettuce"])
    ap.add_argument("--way", choices=["fresh", "kept"], help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    if args.way:  # one way, in this process
        render_all(args.way, args.scenes, seeds, Path(args.out))
        return
    with tempfile.TemporaryDirectory() as tmp:
        result = {}
        for way in ("fresh", "kept"):
            out = Path(tmp) / f"{way}.npz"
            cmd = [sys.executable, __file__, "--way", way, "--out", str(out),
                   "--seeds", args.seeds, "--scenes", *args.scenes]  # fmt: skip
            subprocess.run(cmd, check=True)
            result[way] = dict(np.load(out))
    fresh, kept = result["fresh"], result["kept"]
    observations = jobs(args.scenes, seeds)
    n = len(observations)
    print(f"{n} observations: fresh context {1000 * fresh['seconds'] / n:.1f} ms, kept context "
          f"{1000 * kept['seconds'] / n:.1f} ms per observation")  # fmt: skip
    differ = {scene: 0 for scene in args.scenes}
    for scene, food, seed in observations:
        key = f"{scene}/{food}/{seed}"
        rgb_px = int((fresh[key + "/rgb"] != kept[key + "/rgb"]).any(axis=-1).sum())
        d0, d1 = fresh[key + "/depth"], kept[key + "/depth"]
        depth_px = int((~((d0 == d1) | (np.isnan(d0) & np.isnan(d1)))).sum())
        if rgb_px or depth_px:
            differ[scene] += 1
            print(f"  {key}: {rgb_px} RGB px, {depth_px} depth px")
    print("observations that differ, by scene:", differ)


if __name__ == "__main__":
    main()
