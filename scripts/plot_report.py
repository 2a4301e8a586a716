#!/usr/bin/python3
"""Draws the paper's figures from an updraft output folder (results.json).

Usage: /usr/bin/python3 scripts/plot_report.py OUTPUT_FOLDER
Called by `updraft sweep` and `updraft report`; needs python3-matplotlib (Debian).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MARGIN_FIGURES = [(-0.5, "fig7"), (0.0, "fig8"), (1.0, "fig9"), (2.0, "fig10")]


def save(fig, folder, name):
    fig.tight_layout()
    fig.savefig(os.path.join(folder, name), dpi=110)
    plt.close(fig)


def polar_figures(folder, res):
    polar = res.get("polar", [])
    if not polar:
        return
    alpha = [p["alpha_deg"] for p in polar]
    cl = [p["lift_coefficient"] for p in polar]
    cd = [p["drag_coefficient"] for p in polar]
    ld = [p["lift_to_drag"] for p in polar]
    v = [p["airspeed_m_s"] for p in polar]
    sink = [p["sink_rate_m_s"] for p in polar]
    swept = [a["glide"] for a in res.get("alpha", [])]
    name = res["experiment"]["aircraft"].get("name", "aircraft")

    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    ax.plot(cd, cl, "-", color="tab:blue")
    ax.plot([g["drag_coefficient"] for g in swept], [g["lift_coefficient"] for g in swept], "o", color="tab:red",
            label="swept angles")
    ax.set_xlabel("CD")
    ax.set_ylabel("CL")
    ax.set_title(f"Fig. 3: CL against CD ({name})")
    ax.grid(True, alpha=0.3)
    ax.legend()
    save(fig, folder, "fig3_cl_cd.png")

    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    ax.plot(alpha, cl, "-", color="tab:blue")
    ax.plot([g["alpha_deg"] for g in swept], [g["lift_coefficient"] for g in swept], "o", color="tab:red",
            label="swept angles")
    ax.set_xlabel("angle of attack (deg)")
    ax.set_ylabel("CL")
    ax.set_title("Fig. 4: CL against angle of attack")
    ax.grid(True, alpha=0.3)
    ax.legend()
    save(fig, folder, "fig4_cl_alpha.png")

    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    ax.plot(alpha, ld, "-", color="tab:blue")
    ax.plot([g["alpha_deg"] for g in swept], [g["lift_to_drag"] for g in swept], "o", color="tab:red",
            label="swept angles")
    ax.set_xlabel("angle of attack (deg)")
    ax.set_ylabel("L/D = CL/CD")
    ax.set_title("Fig. 5: aerodynamic quality against angle of attack")
    ax.grid(True, alpha=0.3)
    ax.legend()
    save(fig, folder, "fig5_ld_alpha.png")

    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    pairs = sorted(zip(v, sink))
    ax.plot([p[0] for p in pairs], [-p[1] for p in pairs], "-", color="tab:blue")
    ax.plot([g["airspeed_m_s"] for g in swept], [-g["sink_rate_m_s"] for g in swept], "o", color="tab:red",
            label="swept angles")
    ax.set_xlabel("airspeed V (m/s)")
    ax.set_ylabel("vertical speed in still air (m/s)")
    ax.set_title("Sink polar")
    ax.set_ylim(min(-p[1] for p in pairs if p[0] <= 12) * 1.1 if any(p[0] <= 12 for p in pairs) else None, 0)
    ax.set_xlim(0, min(max(v), 12))
    ax.grid(True, alpha=0.3)
    ax.legend()
    save(fig, folder, "sink_polar.png")


def zone_figure(folder, res):
    rows = res.get("alpha", [])
    if not rows:
        return
    alpha = [a["alpha_deg"] for a in rows]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6, 7), sharex=True)
    for key, label, colour in [("zone_median", "median output uncertain", "tab:blue"),
                               ("zone_misclassified", "> threshold of runs misclassify", "tab:orange")]:
        ax1.plot(alpha, [a[key]["width_m_s"] for a in rows], "o-", color=colour, label=label)
        ax2.fill_between(alpha, [a[key]["lo_m_s"] for a in rows], [a[key]["hi_m_s"] for a in rows], color=colour,
                         alpha=0.3, label=label)
    ax1.axhline(0.6, color="grey", ls="--", label="paper: maximum 0.6 m/s")
    ax1.set_ylabel("zone width (m/s)")
    ax1.set_title("Fig. 6: zone of uncertainty against angle of attack")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    ax2.axhline(0.0, color="black", lw=0.8)
    ax2.set_xlabel("angle of attack (deg)")
    ax2.set_ylabel("zone interval in w (m/s)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    save(fig, folder, "fig6_zone_alpha.png")


def margin_figures(folder, res):
    by_alpha = {round(a["alpha_deg"], 6): a for a in res.get("alpha", [])}
    for alpha, prefix in MARGIN_FIGURES:
        a = by_alpha.get(round(alpha, 6))
        if a is None:
            continue
        m = a["margin"]
        w = [p["w_m_s"] for p in m]
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        ax.fill_between(w, [p["delta_p5_pct"] for p in m], [p["delta_p95_pct"] for p in m], color="tab:blue",
                        alpha=0.2, label="5-95 %")
        ax.fill_between(w, [p["delta_p25_pct"] for p in m], [p["delta_p75_pct"] for p in m], color="tab:blue",
                        alpha=0.4, label="25-75 %")
        ax.plot(w, [p["delta_p50_pct"] for p in m], color="tab:blue", label="median")
        ax.plot(w, [p["delta_mean_pct"] for p in m], color="tab:red", lw=0.8, ls="--", label="mean")
        z = a["zone_median"]
        if z["found"]:
            ax.axvspan(z["lo_m_s"], z["hi_m_s"], color="grey", alpha=0.15, label="zone of uncertainty")
        ax.set_xlabel("vertical air speed w (m/s)")
        ax.set_ylabel("relative error delta (%)")
        ax.set_title(f"Statistical margin of delta at alpha = {alpha:g} deg ({a['runs']} runs)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
        tag = f"{alpha:g}".replace("-", "m")
        save(fig, folder, f"{prefix}_margin_alpha_{tag}.png")


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    folder = sys.argv[1]
    path = os.path.join(folder, "results.json")
    try:
        with open(path, encoding="utf-8") as f:
            res = json.load(f)
    except (OSError, ValueError) as e:
        print(f"{path}: cannot read results: {e}", file=sys.stderr)
        return 1
    polar_figures(folder, res)
    zone_figure(folder, res)
    margin_figures(folder, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
