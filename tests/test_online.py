"""The online loop: configuration, plan, experts' tables, rendering first, and a resumed
episode (after SIGKILL) equal bit for bit to an uninterrupted one.

The episodes are tiny (2 items x 2 attempts, every step a real Drake trial) and use the
pixel context function (block-averaged RGB-D, d = 576) without pretraining, so they need
neither the shipped dataset nor a trained network.
"""

from __future__ import annotations

import json
import os
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

from learning import online
from learning.bandits import ExpDecayConfig, LinUCBConfig, QueryGapConfig, registry
from learning.contexts import PixelContext
from learning.experts import (
    OracleExpert,
    SuccessTable,
    load_success_table,
    parse_answer,
    terminal_preview,
)
from learning.workload import DELAYED
from manipulation.errors import BitesimError, ConfigError
from manipulation.sim_process import LocalSimulator, SimulationProcess
from manipulation.station import CameraConfig, StationOptions

ROOT = Path(__file__).resolve().parents[1]
RATES = {
    "carrot": {"VS-0": 0.2, "VS-90": 0.9, "TV-0": 0.5, "TV-90": 0.4, "TA-0": 0.3, "TA-90": 0.1},
    "banana": {"VS-0": 0.8, "VS-90": 0.3, "TV-0": 0.2, "TV-90": 0.6, "TA-0": 0.1, "TA-90": 0.2},
}


@pytest.fixture(scope="module")
def table_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("table") / "pooled_rates.json"
    path.write_text(json.dumps(RATES))
    return path


def tiny_config(**changes) -> online.OnlineConfig:
    base = dict(
        foods=("banana", "carrot"),
        method="LinUCB-QG",
        policy=QueryGapConfig(w=0.5),
        scenes=("isolated", "wall"),
        items=2,
        attempts=2,
        seed=0,
        expert="oracle",
        pretrain="none",
    )
    return online.OnlineConfig(**{**base, **changes})


# --------------------------------------------------------------------- no simulation
@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"method": "UCB"}, "method"),
        ({"method": "LinUCB"}, "policy"),  # a QueryGapConfig for LinUCB
        ({"w_task": 1.0}, "w_task"),
        ({"foods": ()}, "foods"),
        ({"foods": ("pizza",)}, "foods"),
        ({"scenes": ("moon",)}, "scenes"),
        ({"items": 0}, "items"),
        ({"attempts": 1.5}, "attempts"),
        ({"seed": -1}, "seed"),
        ({"expert": "crowd"}, "expert"),
        ({"pretrain": "TA"}, "pretrain"),
    ],
)
def test_config_errors_name_the_field(changes, field):
    with pytest.raises(ConfigError) as err:
        tiny_config(**changes)
    assert err.value.field == field


def test_config_roundtrips_through_json():
    for cfg in (
        tiny_config(),
        tiny_config(method="LinUCB", policy=LinUCBConfig(alpha=0.3)),
        tiny_config(method="Exp-Decay", policy=ExpDecayConfig(c=0.5), workload=DELAYED),
    ):
        again = online.OnlineConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
        assert again == cfg


def test_plan_is_seeded_and_laid_out_by_item():
    cfg = tiny_config(items=5, attempts=3)
    plan = online.plan_online(cfg)
    assert plan == online.plan_online(cfg)
    assert [p.t for p in plan] == list(range(15))
    assert [(p.item, p.attempt) for p in plan[:4]] == [(0, 0), (0, 1), (0, 2), (1, 0)]
    for i in range(5):
        same = {(p.food, p.scene) for p in plan if p.item == i}
        assert len(same) == 1  # one food and scene per item
    assert len({p.seed for p in plan}) == 15  # a fresh piece per attempt
    # each food appears once before any repeats (a permutation per pass)
    assert {plan[0].food, plan[3].food} == {"banana", "carrot"}
    assert online.plan_online(tiny_config(items=5, attempts=3, seed=1)) != plan


def test_success_tables(tmp_path, table_file):
    t = load_success_table(table_file)
    assert t.best("carrot") == 1 and t.best("banana") == 0
    assert t.validation_foods() == ("banana", "carrot")
    assert OracleExpert(t).answer(_query("carrot")) == 1
    with pytest.raises(BitesimError, match="pizza"):
        t.row("pizza")
    long = tmp_path / "success_rates.csv"
    rows = [
        {"food": f, "scene": "pooled", "action": a, "rate": r, "trials": 10}
        for f, d in RATES.items()
        for a, r in d.items()
    ]
    import pandas as pd

    pd.DataFrame(rows).to_csv(long, index=False)
    assert load_success_table(long).fingerprint() == t.fingerprint()
    with pytest.raises(BitesimError, match="no success table"):
        load_success_table(tmp_path / "missing")


def test_missing_shipped_dataset_is_one_clear_error(monkeypatch, tmp_path):
    import learning.report

    monkeypatch.setattr(learning.report, "SHIPPED_DATASET", tmp_path / "data" / "dataset")
    with pytest.raises(BitesimError, match="no success table for the oracle"):
        load_success_table()


def _query(food: str):
    from learning.experts import Query

    return Query(0, 1, 0, 0, 1, food, "isolated", None, np.zeros((144, 144, 3), np.uint8))


def test_parse_answer_and_preview():
    assert parse_answer("3") == 3 and parse_answer(" ta-90 ") == 5 and parse_answer("VS-0") == 0
    assert parse_answer("skip") is None and parse_answer("S") is None
    for bad in ("6", "-1", "TX-0", "", "2.0"):
        assert parse_answer(bad) == "invalid"
    rgb = np.random.default_rng(0).integers(0, 255, (144, 144, 3), dtype=np.uint8)
    ascii_lines = terminal_preview(rgb, width=20, color=False)
    assert len(ascii_lines) == 10 and all(len(line) == 20 for line in ascii_lines)
    assert len(terminal_preview(rgb, width=20, color=True)) == 10


def test_pixel_context_shape_and_depth_invariance():
    ctx = PixelContext()
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (144, 144, 3), dtype=np.uint8)
    depth = rng.uniform(0.1, 0.2, (144, 144)).astype(np.float32)
    x = ctx(rgb, depth, "isolated")
    assert x.shape == (576,) and np.all(np.isfinite(x))
    # depth is taken relative to the crop's median: a constant offset changes nothing
    assert np.allclose(ctx(rgb, depth + 0.25, "isolated"), x, atol=1e-5)
    depth[:10] = np.nan  # no return -> 0
    assert np.all(np.isfinite(ctx(rgb, depth, "isolated")))


# --------------------------------------------------------------------- with Drake
def test_render_observation_equals_the_observed_trial():
    from manipulation.execute import render_observation, run_observed_trial

    rgb, depth = render_observation("wall", "banana", 5)
    trial = run_observed_trial("wall", "banana", "TA-0", 5)
    assert np.array_equal(rgb, trial.rgb)
    assert np.array_equal(depth, trial.depth, equal_nan=True)


def _episode(out: Path, table: SuccessTable) -> online.OnlineEpisode:
    return online.OnlineEpisode(
        tiny_config(), PixelContext(), OracleExpert(table), out, table=table, progress=lambda s: 0
    )


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, table_file):
    out = tmp_path_factory.mktemp("whole")
    result = _episode(out, load_success_table(table_file)).run()
    return out, result


def _strip(steps):
    """The steps without their wall clocks (NaN made comparable)."""
    out = []
    for s in steps:
        d = {k: v for k, v in s.to_dict().items() if k != "wall"}
        out.append({k: ("nan" if isinstance(v, float) and v != v else v) for k, v in d.items()})
    return out


def test_uninterrupted_episode(uninterrupted):
    out, result = uninterrupted
    assert result.finished and len(result.steps) == 4
    assert result.steps[0].queried  # LinUCB-QG with an empty model asks at first
    assert result.steps[0].action == result.steps[0].oracle
    m = result.summary
    assert m["r_task"] == np.mean([s.success for s in result.steps])
    costs = [s.cost for s in result.steps]
    per_item = -(sum(costs[:2]) + sum(costs[2:])) / 2  # 2 items of 2 attempts
    assert m["r_cl_total"] == -sum(costs) and m["r_cl_item"] == pytest.approx(per_item)
    assert m["M_wt"] == pytest.approx(0.7 * m["r_task"] + 0.3 * per_item)  # the default reading
    assert all(np.isfinite(s.gap) and (s.gap > s.threshold) == s.queried for s in result.steps)
    assert {p.name for p in result.files} == {"steps.csv", "summary.json"}
    assert sorted(p.name for p in (out / "observations").iterdir())[0] == "step_000.png"
    assert set(result.steps[0].wall) == set(online.STAGES)


def test_resume_after_sigkill_is_bit_identical(tmp_path, uninterrupted, table_file):
    """Kill the CLI during step 3, resume: same log, metrics and policy state."""
    pexpect = pytest.importorskip("pexpect")
    whole_out, whole = uninterrupted
    out = tmp_path / "killed"
    args = [
        "-m", "learning.cli", "online", "--out", str(out), "--success-table", str(table_file),
        "--context", "pixels", "--pretrain", "none",
        "--foods", "banana", "carrot", "--scenes", "isolated", "wall", "--items", "2",
        "--attempts", "2", "--param", "0.5", "--alpha", "0.1",  # tiny_config's policy
    ]  # fmt: skip
    env = {**os.environ, "DRAKE_ALLOW_NETWORK": "meshcat"}
    child = pexpect.spawn(sys.executable, args, cwd=str(ROOT), env=env, encoding="utf-8",
                          timeout=180)  # fmt: skip
    child.expect(r"\[  2/4\]")
    child.kill(9)
    child.close()
    meta, _ = online.read_checkpoint(out / online.CHECKPOINT_FILE)
    assert meta["t"] == 2  # the two finished steps, nothing of the third
    resumed = _episode(out, load_success_table(table_file)).run(resume=True)
    assert resumed.finished
    assert _strip(resumed.steps) == _strip(whole.steps)
    assert resumed.summary == whole.summary
    assert np.array_equal(resumed.contexts, whole.contexts)
    a, b = resumed.policy.state_dict(), whole.policy.state_dict()
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert (out / "summary.json").read_text() == (whole_out / "summary.json").read_text()


def test_a_context_row_left_by_a_kill_is_dropped_on_resume(tmp_path, uninterrupted, table_file):
    """The checkpoint keeps no matrices: a resumed episode replays the logged updates on the
    pretrained policy. A kill between a step's context row and its metadata leaves a row
    (here a whole one and half of the next) that the metadata does not count: the resumed
    episode reads past it and writes over it, and equals the uninterrupted one bit for bit."""
    _, whole = uninterrupted
    out = tmp_path / "ep"
    first = _episode(out, load_success_table(table_file)).run(max_steps=2)
    assert not first.finished and len(first.steps) == 2
    side = out / "contexts.f64"
    assert side.stat().st_size == 2 * first.contexts.shape[1] * 8
    with open(side, "ab") as f:
        f.write(np.full(first.contexts.shape[1] + 7, 1e300).tobytes())
    meta, arrays = online.read_checkpoint(out / online.CHECKPOINT_FILE)
    assert meta["t"] == 2 and np.array_equal(arrays["contexts"], first.contexts)
    resumed = _episode(out, load_success_table(table_file)).run(resume=True)
    assert _strip(resumed.steps) == _strip(whole.steps)
    assert np.array_equal(resumed.contexts, whole.contexts)
    a, b = resumed.policy.state_dict(), whole.policy.state_dict()
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert side.stat().st_size == whole.contexts.nbytes
    side.write_bytes(side.read_bytes()[: 8 * whole.contexts.shape[1]])  # 1 of the 4 rows
    with pytest.raises(BitesimError, match="inconsistent checkpoint .* holds 1 of the 4"):
        online.read_checkpoint(out / online.CHECKPOINT_FILE)


def test_observations_rendered_ahead_give_the_same_episode(tmp_path, uninterrupted, table_file):
    """A second child renders the observations 3 steps ahead (as ``bitesim online`` does)
    and is replaced after 3 of them, with two still in flight: the same steps bit for bit."""
    _, whole = uninterrupted
    table = load_success_table(table_file)
    with SimulationProcess(trials_per_child=3, spare_lead_trials=1, counts="observations") as obs:
        episode = online.OnlineEpisode(
            tiny_config(), PixelContext(), OracleExpert(table), tmp_path, table=table,
            progress=lambda s: 0, observer=obs, observe_ahead=3,
        )  # fmt: skip
        result = episode.run()
        assert obs.children_started == 2
    assert _strip(result.steps) == _strip(whole.steps)
    assert np.array_equal(result.contexts, whole.contexts)
    with pytest.raises(BitesimError, match="observe_ahead: got 0; valid: >= 1"):
        online.OnlineEpisode(
            tiny_config(), PixelContext(), OracleExpert(table), tmp_path / "x", observer=obs,
            observe_ahead=0,
        )  # fmt: skip


@pytest.mark.parametrize("guess", ["the policy's", "always wrong"])
def test_speculative_trials_give_the_same_episode(tmp_path, uninterrupted, table_file, guess):
    """The next step's likely trial runs in a second simulator (a child replaced after 2
    trials, as ``bitesim online --speculate`` with --trials-per-child 2): guessed right,
    the step takes its record; guessed wrong, it runs its own. The same steps bit for bit."""
    _, whole = uninterrupted
    table = load_success_table(table_file)
    with SimulationProcess(trials_per_child=2, spare_lead_trials=0, counts="trials") as other:
        episode = online.OnlineEpisode(
            tiny_config(), PixelContext(), OracleExpert(table), tmp_path, table=table,
            progress=lambda s: 0, simulator=LocalSimulator(), observer=other, speculate=True,
        )  # fmt: skip
        if guess == "always wrong":
            right = episode._guess_action
            episode._guess_action = lambda *args: (right(*args) + 1) % 6
        result = episode.run()
    assert _strip(result.steps) == _strip(whole.steps)
    assert np.array_equal(result.contexts, whole.contexts)
    a, b = result.policy.state_dict(), whole.policy.state_dict()
    assert all(np.array_equal(a[k], b[k]) for k in a)
    hits, misses = episode.speculation["hits"], episode.speculation["misses"]
    assert hits + misses == 3  # a guess for every step after the first
    assert (hits, misses) == ((3, 0) if guess == "the policy's" else (0, 3))
    with pytest.raises(BitesimError, match="speculate: needs an observer"):
        online.OnlineEpisode(
            tiny_config(), PixelContext(), OracleExpert(table), tmp_path / "x", speculate=True
        )
    with pytest.raises(BitesimError, match="speculate: not with a replay_dir"):
        online.OnlineEpisode(
            tiny_config(), PixelContext(), OracleExpert(table), tmp_path / "x", speculate=True,
            observer=LocalSimulator(), replay_dir=tmp_path / "r",
        )  # fmt: skip


def test_observe_ahead_needs_the_child_processes(tmp_path, table_file, capsys):
    from learning.cli import main

    args = ["online", "--success-table", str(table_file), "--context", "pixels", "--pretrain",
            "none", "--out", str(tmp_path / "o"), "--in-process"]  # fmt: skip
    assert main([*args, "--observe-ahead", "2"]) == 2
    err = capsys.readouterr().err
    assert "--observe-ahead 2" in err and "valid there: 0" in err and "Traceback" not in err
    assert main([*args, "--speculate"]) == 2
    err = capsys.readouterr().err
    assert "--speculate needs the child processes" in err and "Traceback" not in err
    assert main([*args[:-1], "--speculate", "--replay", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "--speculate cannot be combined with --replay" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists() and not (tmp_path / "r").exists()


def test_resume_refuses_another_episode(tmp_path, uninterrupted, table_file):
    from learning.cli import main

    whole_out, _ = uninterrupted
    common = ["online", "--success-table", str(table_file), "--context", "pixels"]
    common += ["--pretrain", "none"]
    assert main([*common, "--out", str(whole_out), "--resume", "--items", "3"]) == 2
    assert main([*common, "--out", str(whole_out)]) == 2  # an episode is already there
    assert main([*common, "--out", str(tmp_path / "empty"), "--resume"]) == 2
    table = load_success_table(table_file)
    other = online.OnlineEpisode(
        tiny_config(), PixelContext(block=24), OracleExpert(table), whole_out, table=table
    )
    with pytest.raises(BitesimError, match="context"):
        other.run(resume=True)


def test_network_contexts_match_the_features_pipeline_and_drive_an_episode(tmp_path, capsys):
    """A tiny network trained by `learning.features` on a synthetic 144-px dataset: the
    online context function reproduces the pipeline's contexts, and `bitesim online
    --context network` pretrains on them and runs a (one-step) episode."""
    from learning.cli import main
    from learning.contexts import NetworkContext, scene_index_of
    from learning.features.network import FeatureConfig
    from learning.features.pipeline import compute_features, write_outputs
    from learning.features.synthetic import write_synthetic_dataset
    from manipulation.dataset import load_dataset

    root = write_synthetic_dataset(tmp_path / "ds", n_foods=2, trials=2, image_size=144)
    config = FeatureConfig(
        dim=32, channels=(4, 8, 8, 16), epochs=1, batch_size=16, image_size=144, threads=1
    )
    run = compute_features(root, config, train_foods=["all"])
    bandit = tmp_path / "bandit"
    write_outputs(run, bandit)
    data = load_dataset(root)
    ctx = NetworkContext(bandit / "spanet.pt", scene_index=scene_index_of(data.trials))
    rgb, depth = data.observations()
    mine = ctx.batch(rgb, depth, list(data.trials["scene"]))
    assert mine.shape == (len(data.trials), 32)
    assert np.allclose(mine, np.load(bandit / "contexts.npy"), atol=1e-5)
    assert np.allclose(ctx(rgb[3], depth[3], data.trials["scene"][3]), mine[3], atol=1e-5)
    # A pickled copy (what a simulation process receives) carries the path, not the network,
    # and gives the same contexts bit for bit, in this process and in a child.
    copy = pickle.loads(pickle.dumps(ctx))
    assert copy._model is None and copy.fingerprint() == ctx.fingerprint()
    scene = str(data.trials["scene"][3])
    assert np.array_equal(copy(rgb[3], depth[3], scene), ctx(rgb[3], depth[3], scene))
    local = LocalSimulator()
    local.use_context(ctx)
    with SimulationProcess() as sim:
        sim.use_context(ctx)
        seen = sim.observe_context(scene, "banana", 5)
    assert np.array_equal(seen.context, local.observe_context(scene, "banana", 5).context)

    foods = sorted(set(data.trials["food"]))
    args = [
        "online", "--out", str(tmp_path / "ep"), "--success-table", str(root), "--context",
        "network", "--weights", str(bandit / "spanet.pt"), "--bandit-trials",
        str(bandit / "trials.parquet"), "--bandit-contexts", str(bandit / "contexts.npy"),
        "--pretrain", "none", "--foods", foods[0], "--scenes", "isolated", "--items", "1",
        "--attempts", "1",
    ]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "contexts: network" in out and "d=32" in out and "[  1/1]" in out
    assert "pretraining data:" in out and "M_wt" in out


def test_replay_dir_writes_a_meshcat_replay_and_changes_nothing(
    tmp_path, uninterrupted, table_file
):
    _, whole = uninterrupted
    table = load_success_table(table_file)
    ep = online.OnlineEpisode(
        tiny_config(), PixelContext(), OracleExpert(table), tmp_path / "ep", table=table,
        replay_dir=tmp_path / "replays", progress=lambda s: 0,
    )  # fmt: skip
    result = ep.run(max_steps=1)
    assert not result.finished and result.summary == {}
    assert _strip(result.steps) == _strip(whole.steps[:1])
    (html,) = (tmp_path / "replays").iterdir()
    s = whole.steps[0]
    assert html.name == f"step_000_{s.food}_{s.action}.html"
    assert "meshcat" in html.read_text()[:100000].lower()


@pytest.mark.parametrize("method", registry.methods())
def test_every_registered_policy_runs_an_online_episode(method, tmp_path, table_file):
    table = load_success_table(table_file)
    config = tiny_config(method=method, policy=online.policy_config(method), items=1, attempts=1)
    ep = online.OnlineEpisode(
        config, PixelContext(), OracleExpert(table), tmp_path, table=table, progress=lambda s: 0
    )
    result = ep.run()
    assert result.finished and type(result.policy) is registry.kind_of(method).policy_type
    again = online.load_result(tmp_path)
    assert again.config == config and again.summary == result.summary


def test_prepare_builds_every_station_before_the_first_step(tmp_path, table_file, monkeypatch):
    """``prepare`` builds the kept stations of every step's kind up front; the steps then
    build none, and a prepared step equals the same step on a cold cache."""
    from manipulation import trial_setup, warm

    warm.clear()
    episode = _episode(tmp_path / "ep", load_success_table(table_file))
    episode.start()
    kinds = {
        warm.kind_of(s.scene, s.piece, StationOptions(camera=CameraConfig()))
        for s in (trial_setup.setup_trial(p.scene, p.food, p.seed) for p in episode.plan)
    }
    assert episode.prepare() == warm.num_kept() == len(kinds) >= 1
    assert episode.prepare() == 0  # nothing left to build

    def no_build(*args, **kwargs):
        raise AssertionError("a step built a station")

    monkeypatch.setattr(warm, "build_station", no_build)  # a kept station's build
    monkeypatch.setattr(trial_setup, "build_station", no_build)  # a fresh one's
    prepared = episode.step()
    assert prepared.t == 0 and episode.contexts.shape == (1, episode.context.dim)
    monkeypatch.undo()
    warm.clear()  # the same step on stations built by the step itself
    cold = _episode(tmp_path / "cold", load_success_table(table_file))
    cold.start()
    assert _strip([cold.step()]) == _strip([prepared])
    assert np.array_equal(cold.contexts, episode.contexts)
    png = "observations/step_000.png"
    assert (tmp_path / "cold" / png).read_bytes() == (tmp_path / "ep" / png).read_bytes()


@pytest.mark.parametrize(
    ("given", "expected"),
    [
        ({}, "cpus"),
        ({"in_process": True}, False),
        ({"replay": Path("r")}, False),
        ({"observe_ahead": 2}, False),
        ({"speculate": False}, False),
        ({"speculate": True}, True),
        ({"speculate": True, "in_process": True}, "--speculate needs the child processes"),
        ({"speculate": True, "replay": Path("r")}, "cannot be combined with --replay"),
        ({"speculate": True, "observe_ahead": 1}, "--speculate and --observe-ahead 1: choose"),
    ],
)
def test_speculation_is_on_by_default_where_it_can_help(given, expected, monkeypatch):
    from learning import online_run

    monkeypatch.setattr(online_run.os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    options = online_run.OnlineOptions(**given)
    if isinstance(expected, str) and expected != "cpus":
        with pytest.raises(BitesimError, match=expected):
            online_run.speculating(options)
        return
    assert online_run.speculating(options) is (True if expected == "cpus" else expected)
    if expected == "cpus":  # one CPU: the two children would only share it
        monkeypatch.setattr(online_run.os, "sched_getaffinity", lambda pid: {0}, raising=False)
        assert online_run.speculating(options) is False
