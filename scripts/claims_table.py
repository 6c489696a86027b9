#!/usr/bin/env python3
"""Prints the README's claims table (Markdown) from results/baseline/<exp>/claims.json.

Experiments are taken in the order of `order` (the paper's), then any other experiment in the
baseline directory, by name. A claim's reference values (the true model's, the stock PID's) go
in the last column.
"""
import json, pathlib, sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "results/baseline")
order = ["learning", "optimisation", "relevance", "adaptation", "planning", "planning_light"]
names = [e for e in order if (root / e).is_dir()]
names += sorted(p.name for p in root.iterdir() if p.is_dir() and p.name not in order)


def fmt(v):
    if v is None:
        return "not measured"
    a = abs(v)
    return f"{v:.3g}" if (a >= 1e-3 or a == 0) else f"{v:.2e}"


print("| claim | what (as measured) | paper | experiment | value (worst over the seeds) | range | threshold | result | references (worst) |")
print("|---|---|---|---|---|---|---|---|---|")
for exp in names:
    p = root / exp / "claims.json"
    if not p.exists():
        continue
    for c in json.loads(p.read_text()):
        rng = c.get("range") or [None, None]
        r = f"[{fmt(rng[0])}, {fmt(rng[1])}]" if rng[0] is not None else ""
        res = "pass" if c["passed"] else "**FAIL**"
        refs = "; ".join(f"{x['label']} {fmt(x['value'])}" for x in c.get("references", []))
        print(f"| {c['id']} | {c['description']} | {c.get('paper', '')} | `{exp}` | {fmt(c['value'])} | {r} | {c['comparison']} {fmt(c['threshold'])} | {res} | {refs} |")
