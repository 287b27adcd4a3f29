#!/usr/bin/env python3
"""P / P_Eq5 per filling-factor bin of the rate-study folders (rate_study.sh): one row per folder.
Usage: rate_table.py DIR [DIR ...]"""
import csv, glob, sys

BINS = [(0.05, 0.1), (0.1, 0.15), (0.15, 0.2), (0.2, 0.25), (0.25, 0.3)]
print("| folder | " + " | ".join(f"{a}-{b}" for a, b in BINS) + " |")
print("|---" * (len(BINS) + 1) + "|")
for d in sys.argv[1:]:
    rows = []
    for f in sorted(glob.glob(d + "/p_*.csv"), key=lambda x: int(x.rsplit("_", 1)[1][:-4])):
        rows += list(csv.DictReader(open(f)))
    cells = []
    for a, b in BINS:
        r = [float(x["ratio_to_eq5"]) for x in rows if a <= float(x["phi"]) < b]
        cells.append(f"{sum(r) / len(r):.2f}" if r else "-")
    print(f"| {d.rstrip('/').split('/')[-1]} | " + " | ".join(cells) + " |")
