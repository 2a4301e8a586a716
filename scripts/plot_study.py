#!/usr/bin/python3
"""Plots `updraft study`: zone width and centre against angle of attack, per variant.
Usage: /usr/bin/python3 scripts/plot_study.py STUDY_DIR (reads zones.csv, writes study.png)."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    folder = sys.argv[1]
    with open(os.path.join(folder, "zones.csv"), encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    variants = []
    for r in rows:
        if r["variant"] not in variants:
            variants.append(r["variant"])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    colours = plt.cm.tab20.colors  # one colour per variant, up to 20
    for i, v in enumerate(variants):
        rs = [r for r in rows if r["variant"] == v]
        a = [float(r["alpha_deg"]) for r in rs]
        style = dict(lw=2.2, color="black") if v == "base" else dict(lw=1.0, color=colours[i % len(colours)])
        ax1.plot(a, [float(r["width_m_s"]) for r in rs], marker="o", ms=3, label=v, **style)
        ax2.plot(a, [float(r["centre_m_s"]) for r in rs], marker="o", ms=3, label=v, **style)
    ax1.axhline(0.6, color="tab:red", ls="--", lw=0.8, label="paper: 0.6 m/s")
    ax1.set_xlabel("angle of attack (deg)")
    ax1.set_ylabel("zone width (m/s)")
    ax1.set_title("zone of uncertainty: width")
    ax2.axhline(0.0, color="black", lw=0.6)
    ax2.set_xlabel("angle of attack (deg)")
    ax2.set_ylabel("zone centre (m/s)")
    ax2.set_title("zone of uncertainty: centre")
    ax1.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "study.png"), dpi=110)


if __name__ == "__main__":
    main()
