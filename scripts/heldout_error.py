#!/usr/bin/env python3
"""How well the forward model predicts babbling it was not fitted on (a learnability check).

    python3 scripts/heldout_error.py BABBLE.csv --train 20,70,150 [--test-from 150] [--sklearn]

BABBLE.csv is a `sensorimotor babble` CSV. For each training size N, the first N rows are fitted
with `sensorimotor fit` (the library's defaults, relevance determination on) and the rows from
`--test-from` on are predicted with `sensorimotor predict`. Printed per output: the normalised
mean squared error on the held-out rows, MSE / Var(y) (0 is perfect; 1 is no better than the
held-out mean). `--sklearn` adds, at the largest N, scikit-learn's GP (constant x ARD RBF + white
noise, 3 restarts, inputs standardised) and an extra-trees ensemble on the same rows, to tell a fit
of ours that misses from data that does not determine the function (needs scikit-learn).

The binary is `target/release/sensorimotor` unless `SENSORIMOTOR` names another. An output whose
held-out rows are all equal has no variance to normalise by and scores `nan`. Exit codes: 0 done,
1 the binary or scikit-learn missing, 2 bad input (including data `fit` or `predict` refuses).
"""
import argparse
import csv
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
BIN = os.environ.get("SENSORIMOTOR", str(ROOT / "target" / "release" / "sensorimotor"))


def nmse(y, m):
    n = len(y)
    mean = sum(y) / n
    var = sum((v - mean) ** 2 for v in y) / n
    mse = sum((a - b) ** 2 for a, b in zip(y, m)) / n
    return mse / var if var > 0 else float("nan")


def write(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, header)
        w.writeheader()
        w.writerows(rows)


def ours(data, rows, header, ins, outs, n, test, tmp):
    train, model, pred = (tmp / f"train{n}.csv", tmp / f"m{n}.json", tmp / f"p{n}.csv")
    write(train, header, rows[:n])
    for cmd in (
        [BIN, "fit", "--inputs", ",".join(ins), "--outputs", ",".join(outs), "--out", str(model), str(train)],
        [BIN, "predict", "--out", str(pred), str(model), str(tmp / "test.csv")],
    ):
        try:
            r = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as e:
            print(f"heldout_error: cannot run {BIN} (build it, or set SENSORIMOTOR): {e}", file=sys.stderr)
            sys.exit(1)
        if r.returncode != 0:
            print(
                f"heldout_error: sensorimotor {cmd[1]} failed on rows of {data} "
                f"(train{n}.csv: its first {n}; test.csv: from --test-from on): {r.stderr.strip()}",
                file=sys.stderr,
            )
            sys.exit(2 if r.returncode == 2 else 1)
    with open(pred, newline="") as f:
        p = list(csv.DictReader(f))
    return [nmse([float(x[o]) for x in test], [float(x[o + ".mean"]) for x in p]) for o in outs]


def others(rows, ins, outs, n, test_from):
    import warnings

    import numpy as np
    from sklearn.ensemble import ExtraTreesRegressor
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    x = np.array([[float(r[h]) for h in ins] for r in rows])
    mu, sd = x[:n].mean(0), x[:n].std(0) + 1e-12
    xs = (x - mu) / sd
    warnings.filterwarnings("ignore", module="sklearn")  # lengthscales at their bound: irrelevant inputs
    gp, trees = [], []
    for o in outs:
        y = np.array([float(r[o]) for r in rows])
        ym, ys = y[:n].mean(), y[:n].std() or 1.0
        k = ConstantKernel(1.0) * RBF(np.ones(len(ins)), (1e-2, 1e4)) + WhiteKernel(1e-2, (1e-8, 1.0))
        g = GaussianProcessRegressor(k, n_restarts_optimizer=3, random_state=0)
        g.fit(xs[:n], (y[:n] - ym) / ys)
        gp.append(nmse(list(y[test_from:]), list(g.predict(xs[test_from:]) * ys + ym)))
        t = ExtraTreesRegressor(300, random_state=0).fit(x[:n], y[:n])
        trees.append(nmse(list(y[test_from:]), list(t.predict(x[test_from:]))))
    return gp, trees


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("--train", default="20,70,150", help="training sizes, comma-separated")
    ap.add_argument("--test-from", type=int, default=150, help="first held-out row (0-based)")
    ap.add_argument("--sklearn", action="store_true")
    a = ap.parse_args()
    try:
        sizes = sorted({int(v) for v in a.train.split(",")})
    except ValueError:
        sizes = []
    if not sizes or sizes[0] < 1 or a.test_from < 1:
        print(
            f"heldout_error: --train wants positive integers (got {a.train!r}) and --test-from a "
            f"positive row index (got {a.test_from})",
            file=sys.stderr,
        )
        return 2
    if a.sklearn:
        try:
            import numpy  # noqa: F401
            import sklearn  # noqa: F401
        except ImportError as e:
            print(f"heldout_error: --sklearn needs numpy and scikit-learn: {e}", file=sys.stderr)
            return 1
    try:
        with open(a.data, newline="") as f:
            reader = csv.DictReader(f)
            header = list(reader.fieldnames or [])
            rows = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        print(f"heldout_error: cannot read {a.data}: {e}", file=sys.stderr)
        return 2
    ins = [h for h in header if h.split(".")[0] in ("q", "qd", "tau")]
    outs = [h for h in header if h.split(".")[0] in ("dq", "dqd")]
    if not ins or not outs or any(None in r or None in r.values() for r in rows):
        print(f"heldout_error: {a.data} is not a babble CSV (q./qd./tau. and dq./dqd. columns, every row complete)", file=sys.stderr)
        return 2
    if max(sizes) > a.test_from or a.test_from >= len(rows):
        print(
            f"heldout_error: training sizes must not exceed --test-from ({a.test_from}), "
            f"and {a.data} must have rows after it (it has {len(rows)})",
            file=sys.stderr,
        )
        return 2
    test = rows[a.test_from :]
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        write(tmp / "test.csv", header, test)
        table = {f"ours N={n}": ours(a.data, rows, header, ins, outs, n, test, tmp) for n in sizes}
    if a.sklearn:
        gp, trees = others(rows, ins, outs, max(sizes), a.test_from)
        table[f"sklearn GP N={max(sizes)}"] = gp
        table[f"extra trees N={max(sizes)}"] = trees
    cols = list(table)
    print("| output | " + " | ".join(cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for i, o in enumerate(outs):
        print(f"| `{o}` | " + " | ".join(f"{table[c][i]:.2f}" for c in cols) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
