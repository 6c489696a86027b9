#!/usr/bin/env python3
"""Compare `sensorimotor fit` with scikit-learn's GaussianProcessRegressor on the same data.

Usage (from the crate root, after `cargo build --release`):

    python3 -m venv /tmp/skvenv && /tmp/skvenv/bin/pip install scikit-learn
    /tmp/skvenv/bin/python benches/sklearn_compare.py [--n 20 100] [--restarts 4]

For each N it writes one CSV of a 5-joint arm's one-step dynamics (15 inputs q, qd, tau; 10
outputs dq, dqd; the same generator as benches/gp.rs, seeded), fits it with

- ours: `target/release/sensorimotor fit <csv> --no-relevance` (all 15 inputs, the same model
  class as sklearn's), timing from the binary's `fit_seconds` (rayon over outputs, all cores), and
  once more with RAYON_NUM_THREADS=1 (one core, like sklearn);
- sklearn: ConstantKernel * RBF(one length scale per input) + WhiteKernel, zero mean
  (normalize_y=False), from the same data-scaled start (sf = mean(y^2), l_j = std(x_j),
  sn^2 = 0.01 mean(y^2)) inside the same bounds (sf/mean(y^2) in [1e-4, 1e4], sn^2/mean(y^2) in
  [1e-10, 10], l_j/std(x_j) in [1e-2, 1e4]); timed as the sum over outputs; then again with
  `--restarts` random restarts to get sklearn's best log marginal likelihood.

Prints, per output, both log marginal likelihoods (nats, data in their own units) and the
difference, and the time ratio.
"""
import argparse
import warnings
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "sensorimotor"
J = 5


def arm_data(n, seed):
    rng = random.Random(seed)
    dt = 0.05
    inertia = [0.9, 0.7, 0.2, 0.15, 0.1]
    damping = [0.5, 0.5, 0.2, 0.2, 0.1]
    grav = [0.0, 2.0, 0.0, 0.5, 0.0]
    tau_max = [7.0, 7.0, 3.0, 3.0, 3.0]
    rows = []
    for _ in range(n):
        q = [rng.uniform(-1.5, 1.5) for _ in range(J)]
        qd = [rng.uniform(-3.0, 3.0) for _ in range(J)]
        tau = [rng.uniform(-tau_max[j], tau_max[j]) for j in range(J)]
        qdd = [(tau[j] - damping[j] * qd[j] - grav[j] * math.sin(q[j])) / inertia[j] for j in range(J)]
        dq = [qd[j] * dt + 0.5 * qdd[j] * dt * dt for j in range(J)]
        dqd = [qdd[j] * dt for j in range(J)]
        rows.append(q + qd + tau + dq + dqd)
    return rows


def names():
    inputs = [f"{p}{j + 1}" for p in ["q", "qd", "tau"] for j in range(J)]
    outputs = [f"{p}{j + 1}" for p in ["dq", "dqd"] for j in range(J)]
    return inputs, outputs


def ours(csv, inputs, outputs, out, threads=None):
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    cmd = [str(BIN), "fit", str(csv), "--inputs", ",".join(inputs), "--outputs", ",".join(outputs),
           "--no-relevance", "--out", str(out)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    return json.loads(Path(out).read_text())


def sklearn_fit(x, y, restarts, seed):
    m2 = float(np.mean(y * y)) or 1.0
    spread = np.std(x, axis=0)
    spread[spread == 0] = 1.0
    kernel = ConstantKernel(m2, (1e-4 * m2, 1e4 * m2)) * RBF(
        spread.copy(), [(1e-2 * s, 1e4 * s) for s in spread]
    ) + WhiteKernel(0.01 * m2, (1e-10 * m2, 10.0 * m2))
    gpr = GaussianProcessRegressor(kernel=kernel, normalize_y=False, n_restarts_optimizer=restarts,
                                   random_state=seed)
    t = time.perf_counter()
    gpr.fit(x, y)
    return time.perf_counter() - t, float(gpr.log_marginal_likelihood_value_)


def main():
    warnings.filterwarnings("ignore")  # sklearn warns when a bound is reached (noise at its floor)
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[20, 100])
    ap.add_argument("--restarts", type=int, default=4)
    a = ap.parse_args()
    if not BIN.exists():
        sys.exit(f"{BIN} not found: run `cargo build --release` first")
    inputs, outputs = names()
    tmp = Path(tempfile.mkdtemp(prefix="sklearn_compare_"))
    for n in a.n:
        rows = arm_data(n, 42 + n)
        csv = tmp / f"arm_n{n}.csv"
        with open(csv, "w") as f:
            f.write(",".join(inputs + outputs) + "\n")
            for r in rows:
                f.write(",".join(repr(v) for v in r) + "\n")
        data = np.array(rows)
        x, ys = data[:, :15], data[:, 15:]
        m = ours(csv, inputs, outputs, tmp / f"ours_n{n}.json")
        m1 = ours(csv, inputs, outputs, tmp / f"ours1_n{n}.json", threads=1)
        t_sk, t_best = 0.0, 0.0
        print(f"\n== N = {n}, 15 inputs, 10 outputs ==")
        print(f"{'output':8} {'ours LML':>12} {'sklearn LML':>12} {'sk best LML':>12} {'ours - best':>12}")
        worst = float("inf")
        for i, o in enumerate(outputs):
            ts, lml_sk = sklearn_fit(x, ys[:, i], 0, 0)
            tb, lml_best = sklearn_fit(x, ys[:, i], a.restarts, 1)
            lml_best = max(lml_best, lml_sk)
            t_sk += ts
            t_best += tb
            lml_ours = m["outputs"][i]["log_marginal_likelihood"]
            worst = min(worst, lml_ours - lml_best)
            print(f"{o:8} {lml_ours:12.3f} {lml_sk:12.3f} {lml_best:12.3f} {lml_ours - lml_best:12.3f}")
        print(f"ours (all cores): {m['fit_seconds'] * 1e3:.1f} ms; ours (1 thread): {m1['fit_seconds'] * 1e3:.1f} ms")
        print(f"sklearn (same start, 1 run per output): {t_sk * 1e3:.1f} ms; with {a.restarts} restarts: {t_best * 1e3:.1f} ms")
        print(f"ratio sklearn / ours: {t_sk / m['fit_seconds']:.1f}x (all cores), {t_sk / m1['fit_seconds']:.1f}x (1 thread)")
        print(f"worst LML difference ours - sklearn best: {worst:.3f} nats")


if __name__ == "__main__":
    main()
