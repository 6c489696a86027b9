#!/usr/bin/env python3
"""Prints the README's claims table (Markdown) from results/baseline/<exp>/claims.json."""
import json, pathlib, sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "results/baseline")
order = ["learning", "optimisation", "relevance", "adaptation", "planning"]
def fmt(v):
    if v is None:
        return "not measured"
    a = abs(v)
    return f"{v:.3g}" if (a >= 1e-3 or a == 0) else f"{v:.2e}"
print("| claim | what (as measured) | paper | experiment | value (worst over 5 seeds) | range | threshold | result |")
print("|---|---|---|---|---|---|---|---|")
for exp in order:
    p = root / exp / "claims.json"
    if not p.exists():
        continue
    for c in json.loads(p.read_text()):
        rng = c.get("range") or [None, None]
        r = f"[{fmt(rng[0])}, {fmt(rng[1])}]" if rng[0] is not None else ""
        res = "pass" if c["passed"] else "**FAIL**"
        print(f"| {c['id']} | {c['description']} | {c.get('paper', '')} | `{exp}` | {fmt(c['value'])} | {r} | {c['comparison']} {fmt(c['threshold'])} | {res} |")
