#!/usr/bin/python3
"""Plots a real flight scored by `updraft flight`: the track coloured by the netto
detector's calls with the pilot's climbs marked, altitude against time with the climbs
shaded, and every method's calls against time.
Usage: /usr/bin/python3 scripts/plot_flight.py OUT_DIR (reads track.csv, writes flight.png)."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {0: "tab:red", 1: "tab:orange", 2: "tab:green"}


def main():
    folder = sys.argv[1]
    with open(os.path.join(folder, "track.csv"), encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    methods = [k[len("verdict_"):] for k in rows[0] if k.startswith("verdict_")]
    t = [float(r["time_s"]) / 60.0 for r in rows]
    x = [float(r["x_m"]) / 1000.0 for r in rows]
    y = [float(r["y_m"]) / 1000.0 for r in rows]
    z = [float(r["z_m"]) for r in rows]
    climb = [int(r["climb"]) for r in rows]
    fig = plt.figure(figsize=(12, 9))
    ax_map = fig.add_subplot(2, 2, 1)
    ref = "netto" if "netto" in methods else methods[0]
    ax_map.plot(x, y, color="lightgrey", lw=0.6, zorder=1)
    for code, colour in COLOURS.items():
        pts = [(xi, yi) for xi, yi, r in zip(x, y, rows) if r["verdict_" + ref] == str(code)]
        if pts:
            ax_map.scatter(*zip(*pts), s=3, color=colour, zorder=2)
    starts = [i for i in range(len(rows)) if climb[i] >= 0 and (i == 0 or climb[i - 1] != climb[i])]
    ax_map.scatter([x[i] for i in starts], [y[i] for i in starts], marker="^", s=30, facecolors="none",
                   edgecolors="black", zorder=3, label="pilot's climbs")
    ax_map.set_xlabel("east (km)")
    ax_map.set_ylabel("north (km)")
    ax_map.set_aspect("equal")
    ax_map.set_title(f"track, coloured by the {ref} detector")
    ax_map.legend(loc="best", fontsize=8)
    ax_alt = fig.add_subplot(2, 2, 2)
    ax_alt.plot(t, z, color="black", lw=0.8)
    for i in starts:
        j = i
        while j + 1 < len(rows) and climb[j + 1] == climb[i]:
            j += 1
        ax_alt.axvspan(t[i], t[j], color="tab:green", alpha=0.25, lw=0)
    ax_alt.set_xlabel("time (min)")
    ax_alt.set_ylabel("pressure altitude (m)")
    ax_alt.set_title("altitude; shaded: circling climbs")
    ax_calls = fig.add_subplot(2, 1, 2)
    for k, m in enumerate(methods):
        for code, colour in COLOURS.items():
            ts = [ti for ti, r in zip(t, rows) if r["verdict_" + m] == str(code)]
            ax_calls.scatter(ts, [k] * len(ts), s=4, marker="|", color=colour)
    for i in starts:
        j = i
        while j + 1 < len(rows) and climb[j + 1] == climb[i]:
            j += 1
        ax_calls.axvspan(t[i], t[j], color="tab:green", alpha=0.12, lw=0)
    ax_calls.set_yticks(range(len(methods)))
    ax_calls.set_yticklabels(methods)
    ax_calls.set_xlabel("time (min); green rising, orange uncertain, red sinking; shaded: climbs")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "flight.png"), dpi=110)


if __name__ == "__main__":
    main()
