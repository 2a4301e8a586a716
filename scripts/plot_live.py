#!/usr/bin/python3
"""Plots one live flight from `updraft live`: true w, network output and detections
against time. Usage: /usr/bin/python3 scripts/plot_live.py OUT/flight_g1.csv (writes .png)."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    path = sys.argv[1]
    t, w, y, v = [], [], [], []
    with open(path, encoding="utf-8") as f:
        for row in csv.DictReader(f):
            t.append(float(row["time_s"]))
            w.append(float(row["true_w_m_s"]))
            y.append(float(row["output"]))
            v.append(int(row["verdict"]))
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.plot(t, w, color="tab:blue")
    ax1.axhline(0, color="black", lw=0.8)
    ax1.set_ylabel("true vertical air speed w (m/s)")
    ax1.grid(True, alpha=0.3)
    ax1.set_title(path.rsplit("/", 1)[-1].replace(".csv", ""))
    ax2.plot(t, y, color="tab:grey", lw=0.8, label="network output")
    for code, colour, label in [(2, "tab:green", "rising"), (1, "tab:orange", "uncertain"), (0, "tab:red", "sinking")]:
        ts = [ti for ti, vi in zip(t, v) if vi == code]
        ax2.plot(ts, [1.1 if code == 2 else (0.0 if code == 1 else -1.1)] * len(ts), "|", color=colour, label=label)
    ax2.set_ylim(-1.25, 1.25)
    ax2.set_xlabel("simulation time (s)")
    ax2.set_ylabel("output / detection")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path[:-4] + ".png", dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
