#!/usr/bin/env python3
"""Writes the CSV fixtures under tests/data/ used by the `fit`/`predict` CLI tests.

Pure Python (no numpy), seeded, so the files are reproducible:
- babble_two_link.csv: 20 motor-babbling samples of a damped two-joint arm, in the column layout of
  `sensorimotor babble` (q.<joint>, qd.<joint>, tau.<joint>, dq.<joint>, dqd.<joint>), control
  period 0.05 s: dq = qd dt + qdd dt^2 / 2, dqd = qdd dt, qdd = (tau - b qd - g sin q) / I.
- synthetic_15.csv: 120 samples of 15 inputs x0..x14 in [-2, 2]; y = sin(1.5 x3) + 0.4 x9
  (one curved, one linear effect; the other 13 inputs irrelevant) + noise N(0, 0.01^2).
"""
import math
import random
from pathlib import Path

root = Path(__file__).resolve().parent.parent / "tests" / "data"
root.mkdir(parents=True, exist_ok=True)

rng = random.Random(7)
dt = 0.05
joints = ["j1", "j2"]
inertia = [0.8, 0.3]
damping = [0.5, 0.2]
grav = [0.0, 1.5]
rows = []
for _ in range(20):
    q = [rng.uniform(-1.5, 1.5) for _ in joints]
    qd = [rng.uniform(-3.0, 3.0) for _ in joints]
    tau = [rng.uniform(-7.0, 7.0), rng.uniform(-3.0, 3.0)]
    qdd = [(tau[i] - damping[i] * qd[i] - grav[i] * math.sin(q[i])) / inertia[i] for i in range(2)]
    dq = [qd[i] * dt + 0.5 * qdd[i] * dt * dt for i in range(2)]
    dqd = [qdd[i] * dt for i in range(2)]
    rows.append(q + qd + tau + dq + dqd)
header = [f"{p}.{j}" for p in ["q", "qd", "tau", "dq", "dqd"] for j in joints]
with open(root / "babble_two_link.csv", "w") as f:
    f.write(",".join(header) + "\n")
    for r in rows:
        f.write(",".join(repr(v) for v in r) + "\n")

rng = random.Random(11)
with open(root / "synthetic_15.csv", "w") as f:
    f.write(",".join([f"x{j}" for j in range(15)] + ["y"]) + "\n")
    for _ in range(120):
        x = [rng.uniform(-2.0, 2.0) for _ in range(15)]
        y = math.sin(1.5 * x[3]) + 0.4 * x[9] + rng.gauss(0.0, 0.01)
        f.write(",".join(repr(v) for v in x + [y]) + "\n")
print("wrote", root / "babble_two_link.csv", root / "synthetic_15.csv")
