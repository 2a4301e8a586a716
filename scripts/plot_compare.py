#!/usr/bin/python3
"""Plots `updraft compare`: per method, the first glider's open-loop flight (true w with
each method's "rising" calls) and, in closed loop, its altitude against time.
Usage: /usr/bin/python3 scripts/plot_compare.py OUT_DIR (reads flights.csv, writes comparison.png)."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    folder = sys.argv[1]
    with open(os.path.join(folder, "flights.csv"), encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    methods = []
    for r in rows:
        if r["method"] not in methods:
            methods.append(r["method"])
    closed = any(r["loop"] == "closed" for r in rows)
    fig, axes = plt.subplots(2 if closed else 1, 1, figsize=(11, 8 if closed else 4.5), squeeze=False)
    ax = axes[0][0]
    open_rows = [r for r in rows if r["loop"] == "open" and r["method"] == methods[0]]
    t = [float(r["time_s"]) for r in open_rows]
    ax.plot(t, [float(r["true_w_m_s"]) for r in open_rows], color="black", lw=0.8, label="true w (thermals)")
    ax.plot(t, [float(r["true_w_m_s"]) + float(r["gust_m_s"]) for r in open_rows], color="grey", lw=0.4,
            label="with gusts")
    for k, m in enumerate(methods):
        rs = [r for r in rows if r["loop"] == "open" and r["method"] == m and r["verdict"] == "2"]
        ax.scatter([float(r["time_s"]) for r in rs], [-2.5 - 0.4 * k] * len(rs), s=2, marker="|", label=f"{m}: rising")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("w (m/s)")
    ax.set_title("open loop: the same flight for every method (first glider)")
    ax.legend(loc="upper right", fontsize=7, ncol=3)
    if closed:
        ax = axes[1][0]
        for m in methods:
            rs = [r for r in rows if r["loop"] == "closed" and r["method"] == m]
            ax.plot([float(r["time_s"]) for r in rs], [float(r["z_m"]) for r in rs], lw=1.0, label=m)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("altitude (m)")
        ax.set_title("closed loop: each method's first glider circles when its method says so")
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "comparison.png"), dpi=110)


if __name__ == "__main__":
    main()
