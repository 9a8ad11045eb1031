#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Per-key ratios of alternated `vkskin bench --json` runs (bench/ab.sh).

    ab_report.py [--keys REGEX] [--json OUT] RUNS_DIR ROUNDS

RUNS_DIR holds A_1.json, B_1.json, ... A_ROUNDS.json, B_ROUNDS.json. Every numeric leaf is a key
(a {median, min, max} summary counts as one key, its median); for each key present in every run
it prints the median over the rounds of A and of B, and of the per-round ratios B/A their
median and min-max (the ratio of one round compares two runs made one after the other).
"""
import argparse
import json
import os
import re
import statistics
import sys


def leaves(node, prefix=""):
    """(key, value) for every number; a {median, min, max} object gives its median."""
    if isinstance(node, dict):
        if "median" in node and isinstance(node["median"], (int, float)) and not isinstance(node["median"], bool):
            yield prefix, float(node["median"])
            return
        for k, v in node.items():
            yield from leaves(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield prefix, float(node)


def load(path):
    with open(path, encoding="utf-8") as f:
        return dict(leaves(json.load(f)))


def report(runs_dir, rounds, key_filter=""):
    a = [load(os.path.join(runs_dir, f"A_{r}.json")) for r in range(1, rounds + 1)]
    b = [load(os.path.join(runs_dir, f"B_{r}.json")) for r in range(1, rounds + 1)]
    pattern = re.compile(key_filter) if key_filter else None
    rows = []
    for key in a[0]:
        if pattern and not pattern.search(key):
            continue
        if not all(key in run for run in a + b):
            continue
        va = [run[key] for run in a]
        vb = [run[key] for run in b]
        ratios = [y / x for x, y in zip(va, vb) if x != 0.0]
        row = {"key": key, "a_median": statistics.median(va), "b_median": statistics.median(vb)}
        if len(ratios) == rounds:
            row.update(ratio_median=statistics.median(ratios), ratio_min=min(ratios), ratio_max=max(ratios))
        rows.append(row)
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs_dir")
    parser.add_argument("rounds", type=int)
    parser.add_argument("--keys", default="", help="regex searched in each key")
    parser.add_argument("--json", help="also write the rows as JSON here")
    args = parser.parse_args()
    if args.rounds < 1:
        sys.exit("error: rounds must be >= 1")
    rows = report(args.runs_dir, args.rounds, args.keys)
    width = max([len(r["key"]) for r in rows] + [3])
    print(f"{'key':<{width}}  {'A median':>12}  {'B median':>12}  {'B/A median':>10}  B/A min-max")
    for r in rows:
        if "ratio_median" in r:
            ratio = f"{r['ratio_median']:>10.3f}  {r['ratio_min']:.3f}-{r['ratio_max']:.3f}"
        else:
            ratio = f"{'-':>10}  (A is 0 in some round)"
        print(f"{r['key']:<{width}}  {r['a_median']:>12.6g}  {r['b_median']:>12.6g}  {ratio}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"rounds": args.rounds, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
