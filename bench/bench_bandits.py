"""Bandit benchmarks: LinUCB decide + update latency at d = 2048 with 6 actions (one core),
bytes touched per step and the bandwidth bound, mabwiser's LinUCB on the same data, and the
wall time of the whole ``bitesim experiment`` on a 2048-d synthetic dataset of the default
size (16 foods x 3 scenes x 6 actions x 10 trials).

    .venv/bin/python bench/bench_bandits.py [--write FILE]   (record in docs/benchmarks.md)
"""

from __future__ import annotations

import os

from machine_info import describe, publish

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_name] = "1"  # one core (OPENBLAS_CORETYPE, if set, is left alone)

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from learning.bandits import LinUCB, LinUCBConfig  # noqa: E402

D, N_ACTIONS, ALPHA, LAM = 2048, 6, 0.1, 0.1


def machine() -> str:
    return describe(("numpy",))


def read_bandwidth() -> float:
    """Single-core streaming read bandwidth in GB/s: the best of a BLAS dot and a dgemv over
    256 MB of float64 (best of 5 each)."""
    a = np.ones(32 * 1024 * 1024)
    m = a.reshape(4096, 8192)
    v = np.ones(8192)
    best = np.inf
    for f in (lambda: a @ a, lambda: m @ v):
        for _ in range(5):
            t = time.perf_counter()
            f()
            best = min(best, time.perf_counter() - t)
    return a.nbytes / best / 1e9


def contexts(n: int, rng: np.random.Generator) -> np.ndarray:
    """Non-negative, post-ReLU-like contexts of about unit norm."""
    return rng.uniform(0.0, 1.0, size=(n, D)) * np.sqrt(3.0 / D)


def time_policy(policy: LinUCB, X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Per-step seconds of decide + update over the rows of X."""
    out = np.empty(len(X))
    for i, x in enumerate(X):
        t = time.perf_counter()
        a = policy.decide(x)
        policy.update(x, a, y[i, a])
        out[i] = time.perf_counter() - t
    return out


def step_bytes(policy: LinUCB) -> int:  # the primal representations
    """Matrix bytes one step reads/writes: every arm once (decide) + the chosen arm's
    matrix read and written again (update)."""
    arms = policy.model.arms
    per_arm = max(arm.nbytes() for arm in arms)
    return sum(arm.nbytes() for arm in arms) + 2 * per_arm


def bench_ours(rng, steps: int) -> list[dict]:
    rows = []
    X = contexts(steps + 40, rng)
    y = (rng.random((steps + 40, N_ACTIONS)) < 0.5).astype(float)
    cases = [
        (
            "dense float64 (symmetric BLAS)",
            LinUCBConfig(alpha=ALPHA, lam=LAM, bias=False, dense_after=0),
            0,
        ),
        (
            "dense float32 (symmetric BLAS)",
            LinUCBConfig(alpha=ALPHA, lam=LAM, bias=False, dense_after=0, dtype="float32"),
            0,
        ),
        (
            "low-rank, k=180 per action",
            LinUCBConfig(alpha=ALPHA, lam=LAM, bias=False, dense_after=10_000),
            180,
        ),
        (
            "low-rank, k=400 per action",
            LinUCBConfig(alpha=ALPHA, lam=LAM, bias=False, dense_after=10_000),
            400,
        ),
        (
            "default hybrid (dense after 0.35 d), k=180",
            LinUCBConfig(alpha=ALPHA, lam=LAM, bias=False),
            180,
        ),
    ]
    for name, cfg, k in cases:
        policy = LinUCB(cfg, N_ACTIONS, D, np.random.default_rng(0))
        if k:
            Xp = contexts(k * N_ACTIONS, rng)
            policy.model.pretrain(
                Xp,
                np.repeat(np.arange(N_ACTIONS), k),
                (rng.random(k * N_ACTIONS) < 0.5).astype(float),
            )
        time_policy(policy, X[:20], y[:20])  # warm up
        seconds = time_policy(policy, X[20 : 20 + steps], y[20 : 20 + steps])
        rows.append(
            {
                "name": name,
                "policy": policy,
                "median": np.median(seconds),
                "p95": np.percentile(seconds, 95),
                "bytes": step_bytes(policy),
            }
        )
    rows.append(bench_dual(rng, steps, 180))
    return rows


def bench_dual(rng, steps: int, k: int) -> dict:
    """The experiment's representation: the dual form over 2880 dataset rows (the shipped
    dataset's size) with their Gram matrix, k pretraining rows per action."""
    from learning.bandits.gram import GramUCBModel, gram_matrix

    n_rows = 2880
    X = contexts(n_rows, rng)
    cfg = LinUCBConfig(alpha=ALPHA, lam=LAM, bias=True)
    model = GramUCBModel(cfg, N_ACTIONS, gram_matrix(X, True), D)
    pre = rng.choice(n_rows, size=k * N_ACTIONS, replace=False)
    model.pretrain(pre, np.repeat(np.arange(N_ACTIONS), k), (rng.random(pre.size) < 0.5) * 1.0)
    policy = LinUCB(cfg, N_ACTIONS, D, np.random.default_rng(0), model.copy(steps + 20))
    order = rng.integers(n_rows, size=steps + 20)
    y = (rng.random((steps + 20, N_ACTIONS)) < 0.5).astype(float)
    time_policy(policy, order[:20], y[:20])  # warm up
    seconds = time_policy(policy, order[20:], y[20:])
    kk = k + steps // N_ACTIONS
    return {
        "name": f"dual over dataset rows (the experiment's), k={k} per action",
        "policy": policy,
        "median": np.median(seconds),
        "p95": np.percentile(seconds, 95),
        "bytes": 8 * N_ACTIONS * (kk * kk + kk),
    }


def float32_error(rng, steps: int) -> tuple[float, float]:
    """Max |UCB_32 - UCB_64| and max relative width error after ``steps`` identical updates."""
    cfgs = [
        LinUCBConfig(alpha=ALPHA, lam=LAM, bias=False, dense_after=0, dtype=t)
        for t in ("float64", "float32")
    ]
    pols = [LinUCB(c, N_ACTIONS, D, np.random.default_rng(0)) for c in cfgs]
    X = contexts(steps, rng)
    for i, x in enumerate(X):
        a = pols[0].decide(x)
        for p in pols:
            p.update(x, a, float(i % 3 == 0))
    probe = contexts(20, rng)
    ucb_err, width_err = 0.0, 0.0
    for x in probe:
        (_, w0, u0), (_, w1, u1) = pols[0].ucb(x), pols[1].ucb(x)
        ucb_err = max(ucb_err, float(np.abs(u0 - u1).max()))
        width_err = max(width_err, float((np.abs(w0 - w1) / w0).max()))
    return ucb_err, width_err


def bench_mabwiser(rng, steps: int) -> dict:
    """mabwiser LinUCB (re-inverts A on every partial_fit) on the same kind of data, and
    the largest difference between its UCB and ours on identical observations."""
    from mabwiser.mab import MAB, LearningPolicy

    X = contexts(steps + 60, rng)
    y = (rng.random((steps + 60, N_ACTIONS)) < 0.5).astype(float)
    arms = list(range(N_ACTIONS))
    mab = MAB(arms, LearningPolicy.LinUCB(alpha=ALPHA, l2_lambda=LAM), seed=0, n_jobs=1)
    warm_actions = np.tile(arms, 10)
    warm_rewards = y[np.arange(60), warm_actions]
    mab.fit(warm_actions, warm_rewards, X[:60])
    ours = LinUCB(
        LinUCBConfig(alpha=ALPHA, lam=LAM, bias=False, dense_after=0),
        N_ACTIONS,
        D,
        np.random.default_rng(0),
    )
    for x, a, r in zip(X[:60], warm_actions, warm_rewards, strict=True):
        ours.update(x, int(a), float(r))
    seconds, diffs = [], []
    for i in range(60, 60 + steps):
        x = X[i]
        t = time.perf_counter()
        a = int(mab.predict(x[None, :]))
        mab.partial_fit([a], [y[i, a]], x[None, :])
        seconds.append(time.perf_counter() - t)
        theirs = mab.predict_expectations(X[i + 1][None, :]) if i + 1 < len(X) else None
        ours.update(x, a, y[i, a])
        if theirs is not None:
            _, _, u = ours.ucb(X[i + 1])
            diffs.append(max(abs(theirs[k] - u[k]) for k in arms))
    return {
        "median": float(np.median(seconds)),
        "p95": float(np.percentile(seconds, 95)),
        "ucb_diff": float(max(diffs)),
    }


def bench_experiment(workers: int) -> float:
    """Wall seconds of ``bitesim experiment`` (default grid) on synthetic 2048-d data."""
    code = (
        "import sys, learning.cli as c\n"
        "if __name__ == '__main__':\n"
        "    c.SUBCOMMANDS = ['experiment']\n"
        "    sys.exit(c.main(sys.argv[1:]))\n"
    )
    script = Path("/tmp/bitesim_bench_experiment.py")
    script.write_text(code)
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    env["PYTHONPATH"] = str(ROOT)
    t = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            str(script),
            "experiment",
            "--synthetic",
            "--workers",
            str(workers),
            "--out",
            "/tmp/bitesim_bench_experiment",
        ],
        check=True,
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--mabwiser-steps", type=int, default=5)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--skip-experiment", action="store_true")
    ap.add_argument("--write", type=Path, help="also write the Markdown report here")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    bw = read_bandwidth()
    ours = bench_ours(rng, args.steps)
    err_ucb, err_width = float32_error(rng, 300)
    mw = bench_mabwiser(rng, args.mabwiser_steps)
    lines = [
        "# Bandit benchmarks",
        "",
        f"Machine: {machine()}.",
        "",
        f"Measured single-core streaming read bandwidth: {bw:.1f} GB/s.",
        "",
        f"## LinUCB decide + update, d = {D}, {N_ACTIONS} actions, one core",
        "",
        "| representation | median ms | p95 ms | MB touched / step | bound at measured BW (ms) "
        "| median / bound |",
        "|---|---|---|---|---|---|",
    ]
    for r in ours:
        bound = r["bytes"] / (bw * 1e9)
        lines.append(
            f"| {r['name']} | {1e3 * r['median']:.2f} | {1e3 * r['p95']:.2f} "
            f"| {r['bytes'] / 1e6:.1f} | {1e3 * bound:.2f} | {r['median'] / bound:.2f} |"
        )
    dense64 = ours[0]
    lines += [
        "",
        "Bytes/step = every action's matrix read once by decide (dense: upper triangle, "
        "d(d+1)/2 entries; low-rank: U (k x d) and M (k x k)) plus the chosen action's read "
        "and written again by the update. Dense float64: six full 2048x2048 matrices would be "
        f"{6 * D * D * 8 / 1e6:.0f} MB; the symmetric triangle halves that.",
        "",
        f"float32 dense storage after 300 updates: max |UCB32 - UCB64| = {err_ucb:.2e}, "
        f"max relative width error = {err_width:.2e}.",
        "",
        f"## mabwiser LinUCB on the same data ({args.mabwiser_steps} steps)",
        "",
        f"mabwiser predict + partial_fit: median {1e3 * mw['median']:.1f} ms, "
        f"p95 {1e3 * mw['p95']:.1f} ms (it re-inverts the d x d matrix on every fit).",
        f"Ratio mabwiser / ours (dense float64): {mw['median'] / dense64['median']:.0f}x; "
        f"vs ours low-rank k=180: {mw['median'] / ours[2]['median']:.0f}x.",
        f"Max |UCB_mabwiser - UCB_ours| on identical observations: {mw['ucb_diff']:.2e}.",
    ]
    if not args.skip_experiment:
        wall = bench_experiment(args.workers)
        lines += [
            "",
            "## Whole `bitesim experiment`",
            "",
            f"Default grid (9 alphas x 4 pretraining x 5 seeds tuning; 2 workload models "
            f"x 4 w_task x LinUCB / Exp-Decay 4 c x 5 policy seeds / LinUCB-QG 6 w; "
            f"5 seeds) on a synthetic 2048-d dataset of 2880 trials, "
            f"{args.workers} workers: **{wall:.1f} s** wall (target <= 300 s).",
        ]
    publish(lines, args.write)
    return 0


if __name__ == "__main__":
    sys.exit(main())
