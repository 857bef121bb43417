"""``bitesim plan``: plan one primitive (IK, TOPP-RA, Ruckig) and report it.

Plan one bite-acquisition primitive for a trial (food sampled and placed from the seed; the
planner sees the food pose with perception noise) and print the phase durations, peak joint
velocity/acceleration/jerk as a fraction of the limits, the fork tip's deviation from the
entry line and the planning times.
"""

from __future__ import annotations

import argparse
import json

from learning.cli import options


def add_arguments(p: argparse.ArgumentParser) -> None:
    options.add_trial(p)
    options.add_number(p, "--noise-mm", "perception noise, 1-sigma in the plane, mm (default 2; "
                       "0 plans from the truth)")  # fmt: skip
    options.add_flag(p, "--json", "print one JSON object")
    options.add_value(p, "--plot", "FILE.png", "draw joint position, velocity, acceleration and "
                      "jerk against time")  # fmt: skip
    p.set_defaults(func=run, output_files=("plot",))


def plan_report(args) -> tuple[dict, object]:
    """Plan the trial of ``args``; (report dict, TrialPlan)."""
    from manipulation.errors import ConfigError
    from manipulation.foods import get_food
    from manipulation.planning import stroke_deviation
    from manipulation.primitives import PerceptionNoise, get_primitive
    from manipulation.scene_spec import load_scene
    from manipulation.trial_setup import build_trial_station, plan_trial

    spec = load_scene(args.scene)  # validate names before any work
    get_food(args.food)
    get_primitive(args.action, args.primitive)
    noise = PerceptionNoise()
    if args.noise_mm is not None:
        if not 0 <= args.noise_mm <= 20:
            raise ConfigError("--noise-mm", args.noise_mm, "a number in [0, 20]")
        scale = args.noise_mm / 1000 / noise.position_sigma_m
        noise = PerceptionNoise(
            args.noise_mm / 1000, noise.height_sigma_m * scale, noise.yaw_sigma_deg * scale
        )
    station = build_trial_station(str(spec.path), args.food, args.seed)
    tp = plan_trial(
        str(spec.path),
        args.food,
        args.action,
        args.seed,
        noise=noise,
        primitive_file=args.primitive,
        station=station,
    )
    base = {"food": args.food, "scene": spec.name, "seed": args.seed, "action": args.action}
    if tp.error is not None:
        return {**base, **tp.error.as_record()}, tp
    report = {**base, "status": "planned", **tp.plan.summary()}
    dist, angle = stroke_deviation(tp.plan, tp.station, 1000.0, phases=("entry",))
    report["stroke_deviation_mm"] = round(dist * 1000, 4)
    report["orientation_deviation_deg"] = round(float(angle) * 180 / 3.141592653589793, 4)
    report["plan_time_s"] = tp.plan.stats["plan_time_s"]
    return report, tp


def run(args: argparse.Namespace) -> int:
    report, tp = plan_report(args)
    if args.plot is not None and tp.plan is not None:
        report["plot"] = str(plot_plan(tp.plan, args.plot))
    if args.json:
        print(json.dumps(report))
    else:
        print(format_report(report))
    return 0 if report["status"] == "planned" else 1


def format_report(r: dict) -> str:
    head = f"{r['action']} on {r['food']} ({r['scene']}, seed {r['seed']})"
    if r["status"] != "planned":
        return f"{head}: PLANNING FAILURE at stage {r['stage']}: {r['constraint']}\n  {r['detail']}"
    pf = r["peak_fraction"]
    t = r["timing_s"]
    lines = [
        f"{head}: planned, {r['duration_s']:.3f} s, fork yaw {r['yaw_deg']:.1f} deg, "
        f"insertion {1000 * r['insertion_depth_m']:.1f} mm",
        "  phase    duration_s  toppra_s  time_scale",
    ]
    for name, ph in r["phases"].items():
        lines.append(
            f"  {name:8} {ph['duration_s']:10.3f} {ph['toppra_duration_s']:9.3f} "
            f"{ph['time_scale']:11.3f}"
        )
    lines += [
        f"  peak / limit: velocity {pf['velocity']:.3f}  acceleration {pf['acceleration']:.3f}"
        f"  jerk {pf['jerk']:.3f}",
        f"  entry stroke: tip within {r['stroke_deviation_mm']:.3f} mm of the line, "
        f"{r['orientation_deviation_deg']:.3f} deg of the orientation (1 kHz)",
        f"  plan time {1000 * r['plan_time_s']:.1f} ms: IK {1000 * t['ik_s']:.1f} ms "
        f"({r['ik_solves']} SNOPT solves, {1000 * r['ik_solve_time_s']:.1f} ms in SNOPT), "
        f"collision {1000 * t['collision_s']:.1f} ms, TOPP-RA {1000 * t['toppra_s']:.1f} ms, "
        f"Ruckig {1000 * t['ruckig_s']:.1f} ms",
    ]
    if "plot" in r:
        lines.append(f"  plot: {r['plot']}")
    return "\n".join(lines)


def plot_plan(plan, path: str):
    """Joint q, q', q'', q''' against time (1 kHz) with the limits; phases shaded."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    t = np.arange(0.0, plan.duration + 1e-3, 1e-3)
    q, v, a, j = plan.sample(t)
    lim = plan.limits
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    labels = ("position (rad)", "velocity (rad/s)", "acceleration (rad/s²)", "jerk (rad/s³)")
    limits = (None, lim.velocity, lim.acceleration, lim.jerk)
    for ax, data, label, limit in zip(axes, (q, v, a, j), labels, limits, strict=True):
        for k in range(data.shape[1]):
            (line,) = ax.plot(t, data[:, k], lw=1.0, label=f"joint {k + 1}")
            if limit is not None:
                for sign in (1, -1):
                    ax.axhline(sign * limit[k], color=line.get_color(), ls=":", lw=0.8)
        ax.set_ylabel(label)
        for ph in plan.phases:
            if ph.name in ("entry", "lift"):
                ax.axvspan(ph.t0, ph.t0 + ph.duration, color="0.92", zorder=0)
    axes[0].legend(ncol=6, fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time (s); shaded: entry and lift strokes; dotted: limits")
    fig.suptitle(f"{plan.primitive.name}: {plan.duration:.2f} s")
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
