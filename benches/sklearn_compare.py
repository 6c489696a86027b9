#!/usr/bin/env python3
"""Our `sensorimotor fit` against scikit-learn's GaussianProcessRegressor, on data it makes itself.

The data are the one-step dynamics of a 5-joint arm, like the forward model's: 15 inputs
`S = [q1..q5, qd1..qd5]`, `A = [tau1..tau5]`, 10 outputs `dS = [dq1..dq5, dqd1..dqd5]`,

    qdd_j = (tau_j - b_j qd_j - g_j sin(q_j + c_j q_{j+1})) / I_j,
    dq_j = qd_j dt + qdd_j dt^2 / 2,   dqd_j = qdd_j dt,   dt = 0.05 s,

with the arm's constants (inertia I, damping b, gravity g, coupling c, torque range) drawn from the
seed, so every seed is another arm. Each output depends on 2 to 4 of the 15 inputs; the others are
irrelevant to it. Gaussian noise of std `--noise` (default 0.01) is added to the training targets;
the held-out targets (`--test` samples, default 500) are noise-free, so the held-out RMSE measures
the error of the learned function itself.

Per seed, training-set size N and output, both sides fit one GP with the squared-exponential ARD
kernel and white noise, zero prior mean, on the raw targets (so their log marginal likelihoods are
the same quantity):

- ours: `sensorimotor fit` on that output alone, single-threaded (`RAYON_NUM_THREADS=1`), with the
  default settings plus `--fit-args`; the LML compared is `log_marginal_likelihood_full` (before
  relevance pruning), the RMSE is that of the model `fit` writes (pruned: what a user gets), through
  `sensorimotor predict`; the time is the `fit_seconds` it reports.
- scikit-learn: `ConstantKernel() * RBF(ones(15)) + WhiteKernel()` with scikit-learn's default
  bounds (noise variance >= 1e-5, its default floor), `alpha` 1e-10, `normalize_y=False`, one
  thread (OMP/OpenBLAS/MKL), in two variants: one start (`n_restarts_optimizer=0`) and
  `--sk-restarts` random restarts (default 4, i.e. 5 starts). "Best" is the variant with the higher
  LML; the time is `time.process_time()` of `fit`. scikit-learn's results are cached in `--cache`
  (they do not depend on our code).

Prints, per N: the LML gap (ours - scikit-learn's best; negative = ours lower) as min / median and
how many outputs are more than 1 nat below; the held-out RMSE ratio (ours / scikit-learn's best) as
median / geometric mean / max and how many outputs exceed 1.15; the speed ratio (scikit-learn's
time / ours, median over outputs) against its best variant and against its one-start variant.

Usage: python3 benches/sklearn_compare.py [--bin target/release/sensorimotor] [--seeds 1,2,3,4,5]
       [--n 20,50,100,200,400] [--fit-args "--restarts 2"] [--json out.json]
Needs numpy and scikit-learn (`pip install scikit-learn numpy`).
"""

import argparse
import csv
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import numpy as np  # noqa: E402

JOINTS = 5
DT = 0.05
INPUTS = [f"q{j}" for j in range(1, 6)] + [f"qd{j}" for j in range(1, 6)] + [f"tau{j}" for j in range(1, 6)]
OUTPUTS = [f"dq{j}" for j in range(1, 6)] + [f"dqd{j}" for j in range(1, 6)]


def arm(seed):
    """The arm's constants for a seed."""
    r = np.random.default_rng(1000 + seed)
    return {
        "inertia": r.uniform(0.1, 1.0, JOINTS),
        "damping": r.uniform(0.1, 0.6, JOINTS),
        "gravity": r.uniform(0.0, 2.5, JOINTS) * (r.uniform(size=JOINTS) < 0.7),
        "coupling": np.append(r.uniform(0.0, 0.6, JOINTS - 1), 0.0),
        "tau_max": r.uniform(2.0, 8.0, JOINTS),
    }


def sample(p, n, r):
    """`n` samples `(x, f(x))` of arm `p`, noise-free."""
    q = r.uniform(-1.5, 1.5, (n, JOINTS))
    qd = r.uniform(-3.0, 3.0, (n, JOINTS))
    tau = r.uniform(-1.0, 1.0, (n, JOINTS)) * p["tau_max"]
    q_next = np.hstack([q[:, 1:], np.zeros((n, 1))])
    grav = p["gravity"] * np.sin(q + p["coupling"] * q_next)
    qdd = (tau - p["damping"] * qd - grav) / p["inertia"]
    y = np.hstack([qd * DT + 0.5 * qdd * DT * DT, qdd * DT])
    return np.hstack([q, qd, tau]), y


def data(seed, n, n_test, noise):
    """Training set (noisy targets) and held-out set (noise-free targets) for `(seed, n)`."""
    p = arm(seed)
    r = np.random.default_rng(seed * 7919 + n)
    x, f = sample(p, n, r)
    y = f + noise * r.standard_normal(f.shape)
    xt, ft = sample(p, n_test, np.random.default_rng(seed * 7919 + 1))
    return x, y, xt, ft


def write_csv(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in rows:
            w.writerow([repr(float(v)) for v in row])


def rmse(a, b):
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def sklearn_kernel(variant, x, y):
    """scikit-learn's kernel for a variant:

    - "default": its default start and bounds (`ConstantKernel() * RBF(ones) + WhiteKernel()`,
      every bound [1e-5, 1e5], so noise variance >= 1e-5: scikit-learn's default floor);
    - "scaled": our data-scaled start (`sf = mean(y^2)`, `l_j = std(x_j)`, `sn^2 = 0.01 mean(y^2)`),
      wide bounds relative to the data (`sf / mean(y^2)` in [1e-5, 1e5], `l_j / std(x_j)` in
      [1e-3, 1e7]) and scikit-learn's default noise bounds [1e-5, 1e5];
    - "interp" (for information, not a reference): the data-scaled start inside our former default
      bounds, with the noise floor `sn^2 / mean(y^2) >= 1e-10` (`sf / mean(y^2)` in [1e-4, 1e4],
      `l_j / std(x_j)` in [1e-2, 1e4]): with it scikit-learn also interpolates at small N.
    """
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    if variant == "default":
        return ConstantKernel() * RBF(np.ones(x.shape[1])) + WhiteKernel()
    m2 = float(np.mean(y * y)) or 1.0
    spread = np.std(x, axis=0)
    spread[spread == 0] = 1.0
    if variant == "scaled":
        return ConstantKernel(m2, (1e-5 * m2, 1e5 * m2)) * RBF(
            spread.copy(), [(1e-3 * s, 1e7 * s) for s in spread]
        ) + WhiteKernel(max(0.01 * m2, 2e-5), (1e-5, 1e5))
    return ConstantKernel(m2, (1e-4 * m2, 1e4 * m2)) * RBF(
        spread.copy(), [(1e-2 * s, 1e4 * s) for s in spread]
    ) + WhiteKernel(0.01 * m2, (1e-10 * m2, 10.0 * m2))


def fit_sklearn(x, y, xt, ft, variant, restarts, seed):
    """One scikit-learn fit: LML, held-out RMSE, CPU seconds, and the fitted kernel."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor

    gp = GaussianProcessRegressor(sklearn_kernel(variant, x, y), alpha=1e-10, normalize_y=False,
                                  n_restarts_optimizer=restarts, random_state=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        t = time.process_time()
        gp.fit(x, y)
        secs = time.process_time() - t
    return {
        "lml": float(gp.log_marginal_likelihood_value_),
        "rmse": rmse(gp.predict(xt), ft),
        "seconds": secs,
        "kernel": str(gp.kernel_),
    }


VARIANTS = ("default", "scaled", "interp")
REFERENCE = ("default", "scaled")


def sklearn_results(seed, n, out, args, x, y, xt, ft):
    """Every scikit-learn variant's result (cached): `<variant>_1` one start, `<variant>_R`
    with `--sk-restarts` random restarts."""
    import sklearn

    res = {}
    for variant in args.variants.split(","):
        key = f"sk{sklearn.__version__}_{variant}_s{seed}_n{n}_{out}_r{args.sk_restarts}_noise{args.noise}_t{args.test}.json"
        path = os.path.join(args.cache, key)
        if os.path.exists(path):
            with open(path) as fh:
                res.update(json.load(fh))
            continue
        r = {
            f"{variant}_1": fit_sklearn(x, y, xt, ft, variant, 0, seed),
            f"{variant}_R": fit_sklearn(x, y, xt, ft, variant, args.sk_restarts, seed),
        }
        os.makedirs(args.cache, exist_ok=True)
        with open(path, "w") as fh:
            json.dump(r, fh)
        res.update(r)
    return res


def fit_ours(args, tmp, j, x, y, xt, binary=None):
    train = os.path.join(tmp, "train.csv")
    test = os.path.join(tmp, "test.csv")
    model = os.path.join(tmp, f"model_{OUTPUTS[j]}.json")
    pred = os.path.join(tmp, f"pred_{OUTPUTS[j]}.csv")
    write_csv(train, INPUTS + [OUTPUTS[j]], np.hstack([x, y[:, j : j + 1]]))
    write_csv(test, INPUTS, xt)
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    binary = binary or args.bin
    cmd = [binary, "fit", train, "--inputs", ",".join(INPUTS), "--outputs", OUTPUTS[j], "--out", model]
    cmd += args.fit_args.split()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    subprocess.run([binary, "predict", model, test, "--out", pred], check=True, env=env, stdout=subprocess.DEVNULL)
    with open(model) as fh:
        m = json.load(fh)
    o = m["outputs"][0]
    with open(pred) as fh:
        mean = [float(r[f"{OUTPUTS[j]}.mean"]) for r in csv.DictReader(fh)]
    return {
        "lml_full": o.get("log_marginal_likelihood_full", o["log_marginal_likelihood"]),
        "lml": o["log_marginal_likelihood"],
        "noise_std": o["noise_std"],
        "kept": o["kept_inputs"],
        "seconds": cpu,
        "wall_fit_seconds": m["fit_seconds"],
        "mean": mean,
    }


# scikit-learn's reference configurations (variant _ starts: `1` one start, `R` with
# `--sk-restarts` random restarts): the candidates for "the cheapest of equal likelihood"
CONFIGS = ("default_1", "scaled_1", "default_R", "scaled_R")
# "equal likelihood": scikit-learn's LML at least ours minus this (nats)
EQUAL_NATS = 0.1


def time_sklearn(x, y, key, args, seed):
    """Best-of-`--repeats` process time (s) of scikit-learn's fit in configuration `key`."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor

    variant, starts = key.split("_")
    restarts = 0 if starts == "1" else args.sk_restarts
    best = math.inf
    for _ in range(args.repeats):
        gp = GaussianProcessRegressor(sklearn_kernel(variant, x, y), alpha=1e-10, normalize_y=False,
                                      n_restarts_optimizer=restarts, random_state=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            t = time.process_time()
            gp.fit(x, y)
            best = min(best, time.process_time() - t)
    return best


def ours_best_of(args, tmp, j, x, y, xt, binary):
    """Our fit `--repeats` times: the first run's results, the best process time (`seconds`, the
    child's user + system CPU, process start and file I/O included) and best `fit_seconds`."""
    runs = [fit_ours(args, tmp, j, x, y, xt, binary) for _ in range(max(1, args.repeats))]
    r = dict(runs[0])
    r["seconds"] = min(v["seconds"] for v in runs)
    r["wall_fit_seconds"] = min(v["wall_fit_seconds"] for v in runs)
    return r


def target_lml(sk, lml):
    """The LML a configuration must reach to count as equal to ours, and whether any reaches it:
    ours minus EQUAL_NATS, or, where no configuration gets that far (ours is higher), scikit-learn's
    best minus EQUAL_NATS (the set is then marked: scikit-learn reaches no equal likelihood at any
    cost)."""
    top = max(sk[c]["lml"] for c in CONFIGS)
    if top >= lml - EQUAL_NATS:
        return lml - EQUAL_NATS, True
    return top - EQUAL_NATS, False


def equal_likelihood(sk, lml, timed):
    """The cheapest configuration (by the best-of times in `timed`) whose LML reaches
    `target_lml`, and whether it is really equal (False: ours is higher than any)."""
    t, really = target_lml(sk, lml)
    ok = [c for c in CONFIGS if sk[c]["lml"] >= t and c in timed]
    return min(ok, key=lambda c: timed[c]), really


def candidates(sk, lml):
    """The configurations to time for `lml`: every one reaching `target_lml`, except a restarted
    one whose one-start run reaches it too (the restarted run starts with that run, so it costs
    more)."""
    ok = [c for c in CONFIGS if sk[c]["lml"] >= target_lml(sk, lml)[0]]
    return [c for c in ok if not (c.endswith("_R") and c.replace("_R", "_1") in ok)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default="target/release/sensorimotor", help="the sensorimotor binary")
    ap.add_argument("--bin-before", help="a second binary (e.g. before a change), timed in the same run")
    ap.add_argument("--seeds", default="1,2,3,4,5", help="data seeds (each is another arm)")
    ap.add_argument("--n", default="20,50,100,200,400", help="training-set sizes")
    ap.add_argument("--outputs", default=",".join(OUTPUTS), help="outputs to fit (default: all 10)")
    ap.add_argument("--test", type=int, default=500, help="held-out samples (noise-free targets)")
    ap.add_argument("--noise", type=float, default=0.01, help="std of the training targets' noise")
    ap.add_argument("--sk-restarts", type=int, default=4, help="scikit-learn's n_restarts_optimizer")
    ap.add_argument("--variants", default=",".join(VARIANTS),
                    help="scikit-learn variants to fit (the references default,scaled are needed; interp is for information)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="best-of count of every timing (ours and scikit-learn's, in this run); 0: "
                         "the quality table only, with the cached one-shot scikit-learn times")
    ap.add_argument("--fit-args", default="", help="extra arguments to `sensorimotor fit`")
    ap.add_argument("--cache", default=os.path.join(tempfile.gettempdir(), "sklearn_compare_cache"))
    ap.add_argument("--json", help="write every per-output result here")
    ap.add_argument("--sklearn-only", action="store_true", help="only fill the scikit-learn cache")
    args = ap.parse_args()
    bins = [("ours", args.bin)] + ([("before", args.bin_before)] if args.bin_before else [])
    for _, b in bins:
        if not os.path.exists(b):
            sys.exit(f"error: {b} not found: build it with `cargo build --release` or pass --bin")
    seeds = [int(s) for s in args.seeds.split(",")]
    sizes = [int(s) for s in args.n.split(",")]
    outs = [OUTPUTS.index(o) for o in args.outputs.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            for seed in seeds:
                x, y, xt, ft = data(seed, n, args.test, args.noise)
                for j in outs:
                    name = OUTPUTS[j]
                    sk = sklearn_results(seed, n, name, args, x, y[:, j], xt, ft[:, j])
                    # scikit-learn's best: the restarted run (its first start is the one-start
                    # run's, so its LML is at least as high) of the reference variant with the
                    # higher LML
                    best_key = max((f"{v}_R" for v in REFERENCE), key=lambda k: sk[k]["lml"])
                    best = sk[best_key]
                    one = sk[best_key.split("_")[0] + "_1"]
                    interp = sk.get("interp_R", {"lml": math.nan, "rmse": math.nan})
                    if args.sklearn_only:
                        continue
                    row = {"n": n, "seed": seed, "output": name}
                    timed = {}
                    for tag, binary in bins:
                        ours = ours_best_of(args, tmp, j, x, y, xt, binary)
                        row.update({
                            f"{tag}_lml_full": ours["lml_full"], f"{tag}_lml": ours["lml"],
                            f"{tag}_rmse": rmse(ours["mean"], ft[:, j]), f"{tag}_seconds": ours["seconds"],
                            f"{tag}_wall_fit_seconds": ours["wall_fit_seconds"],
                            f"{tag}_noise_std": ours["noise_std"], f"{tag}_kept": ours["kept"],
                        })
                        if args.repeats > 0:
                            for c in candidates(sk, ours["lml_full"]) + [best_key]:
                                if c not in timed:
                                    timed[c] = time_sklearn(x, y[:, j], c, args, seed)
                    if args.repeats == 0:
                        timed = {c: sk[c]["seconds"] for c in CONFIGS}
                    for tag, _ in bins:
                        eq, really = equal_likelihood(sk, row[f"{tag}_lml_full"], timed)
                        row[f"{tag}_sk_equal"] = eq
                        row[f"{tag}_sk_equal_reached"] = really
                        row[f"{tag}_sk_equal_seconds"] = timed[eq]
                        row[f"{tag}_sk_equal_lml"] = sk[eq]["lml"]
                    row.update({
                        "sk_lml": best["lml"], "sk_rmse": best["rmse"], "sk_seconds": timed[best_key],
                        "sk_best": best_key, "sk_interp_lml": interp["lml"], "sk_interp_rmse": interp["rmse"], "sk_one_lml": one["lml"], "sk_one_rmse": one["rmse"],
                        "sk_one_seconds": sk[best_key.split("_")[0] + "_1"]["seconds"], "sk_kernel": best["kernel"],
                        "sk_timed": timed,
                        "sk_all": {k: {"lml": v["lml"], "rmse": v["rmse"], "seconds": v["seconds"]} for k, v in sk.items()},
                    })
                    rows.append(row)
                print(f"# done N={n} seed={seed}", file=sys.stderr, flush=True)
    if args.sklearn_only:
        return
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    print(f"{len(seeds)} seeds x {len(outs)} outputs per N; noise std {args.noise}; held-out {args.test} noise-free;"
          f" scikit-learn {args.sk_restarts} restarts; ours `fit {args.fit_args}`")
    print("| N | LML gap min / median (nats) | gaps < -1 nat | RMSE ratio median / geo-mean / max |"
          " ratio > 1.15 | RMSE ours / sk (median) | speed vs sk best (median) | vs sk one start |")
    print("|---|---|---|---|---|---|---|---|")
    for n in sizes:
        r = [row for row in rows if row["n"] == n]
        gap = [row["ours_lml_full"] - row["sk_lml"] for row in r]
        ratio = [row["ours_rmse"] / row["sk_rmse"] for row in r]
        geo = math.exp(statistics.mean(math.log(v) for v in ratio))
        sp = [row["sk_seconds"] / row["ours_seconds"] for row in r]
        sp1 = [row["sk_one_seconds"] / row["ours_seconds"] for row in r]
        print(f"| {n} | {min(gap):.2f} / {statistics.median(gap):.2f} | {sum(g < -1 for g in gap)} of {len(r)}"
              f" | {statistics.median(ratio):.3f} / {geo:.3f} / {max(ratio):.2f} | {sum(v > 1.15 for v in ratio)}"
              f" | {statistics.median(row['ours_rmse'] for row in r):.4f} / {statistics.median(row['sk_rmse'] for row in r):.4f}"
              f" | {statistics.median(sp):.1f}x | {statistics.median(sp1):.1f}x |")
    how = (f"best of {args.repeats} in this run, process time" if args.repeats > 0
           else "one-shot scikit-learn times from the cache")
    print()
    print(f"Speed against scikit-learn's cheapest configuration of equal likelihood (its LML >= ours - {EQUAL_NATS} nat,"
          f" or, marked *, >= its best - {EQUAL_NATS} where no configuration reaches ours; candidates"
          f" {', '.join(CONFIGS)}), {how}:")
    print("| N | binary | sets | sets * | ratio vs cheapest equal: median / worst / best | vs best variant: median / worst |")
    print("|---|---|---|---|---|---|")
    for n in sizes:
        r = [row for row in rows if row["n"] == n]
        for tag, _ in bins:
            eq = [row[f"{tag}_sk_equal_seconds"] / row[f"{tag}_seconds"] for row in r]
            bv = [row["sk_seconds"] / row[f"{tag}_seconds"] for row in r]
            none = sum(1 for row in r if not row[f"{tag}_sk_equal_reached"])
            print(f"| {n} | {tag} | {len(r)} | {none} | {statistics.median(eq):.1f}x / {min(eq):.1f}x / {max(eq):.1f}x"
                  f" | {statistics.median(bv):.1f}x / {min(bv):.1f}x |")
    print()
    print("Per set (ours' LML before pruning; scikit-learn's cheapest configuration of equal likelihood, its LML and"
          " time; our time; the ratio; and the ratio against the best variant):")
    head = "| N | seed | output | " + " | ".join(
        f"{t} LML | {t} sk equal (LML) | sk s | {t} s | {t} ratio | {t} vs best" for t, _ in bins) + " |"
    print(head)
    print("|" + "---|" * (3 + 6 * len(bins)))
    for row in rows:
        cells = [str(row["n"]), str(row["seed"]), row["output"]]
        for tag, _ in bins:
            eq = row[f"{tag}_sk_equal"] + ("" if row[f"{tag}_sk_equal_reached"] else " *")
            cells += [f"{row[f'{tag}_lml_full']:.2f}",
                      f"{eq} ({row[f'{tag}_sk_equal_lml']:.2f})",
                      f"{row[f'{tag}_sk_equal_seconds']:.3f}",
                      f"{row[f'{tag}_seconds']:.4f}",
                      f"{row[f'{tag}_sk_equal_seconds'] / row[f'{tag}_seconds']:.1f}x",
                      f"{row['sk_seconds'] / row[f'{tag}_seconds']:.1f}x"]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
