"""The demo's online episode: the evaluation's defaults ask the expert, say why, and are
shown beside LinUCB alone on the same items and seeds. Live Drake trials on the shipped
defaults: the shipped trial dataset and the network trained on it (built into data/bandit
on first use, ~2 min on 2 cores, as `make demo` does; a network trained for one epoch
does not tell the foods apart well enough to ask)."""

from __future__ import annotations

import csv
import os
from types import SimpleNamespace

import numpy as np
import pandas as pd

from learning import online
from learning.cli import demo
from learning.online_run import SPECULATE_MIN_CPUS


def test_the_demo_episode_asks_and_is_compared_with_linucb_alone(tmp_path, capsys):
    from learning import shipped

    root = shipped.DATASET_DIR
    bandit = shipped.ensure_bandit_data()
    best = pd.DataFrame([{"w_task": 0.7, "method": "LinUCB-QG", "param": online.DEFAULT_W}])
    result = SimpleNamespace(alpha=online.DEFAULT_ALPHA, tables={("main", "M_wt"): best})

    out_dir = demo.online_episode(tmp_path / "demo", 0, root, bandit, result)

    text = capsys.readouterr().out
    with open(out_dir / "steps.csv") as f:
        steps = list(csv.DictReader(f))
    assert len(steps) == demo.ONLINE_ITEMS * demo.ONLINE_ATTEMPTS
    assert {s["scene"] for s in steps} == {"isolated"}  # on the plate
    asked = [s for s in steps if s["queried"] == "True"]
    assert asked, text
    for s in steps:  # every decision logs its reason: the gap against w * c_CL(t)
        gap, threshold = float(s["gap"]), float(s["threshold"])
        assert np.isfinite(gap) and (gap > threshold) == (s["queried"] == "True")
        assert float(s["threshold"]) == online.DEFAULT_W * float(s["query_cost"])
    assert "gap " in text and "> w*c_CL" in text
    assert "LinUCB alone" in text and "M_wt" in text.split("LinUCB alone")[-1]
    config_ = online.load_result(out_dir).config
    assert config_.policy.w == online.DEFAULT_W
    assert config_.policy.linucb.alpha == online.DEFAULT_ALPHA
    # Speculating (the default on two CPUs), the closing stage line says its sums overlap.
    stage_lines = [line for line in text.splitlines() if line.startswith("wall time per stage")]
    speculating = len(os.sched_getaffinity(0)) >= SPECULATE_MIN_CPUS
    assert stage_lines and all(
        ("the stages overlap" in line) == speculating for line in stage_lines
    ), stage_lines
