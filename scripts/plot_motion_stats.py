#!/usr/bin/python3
"""Figures of `fingertrack motion stats`: plot_motion_stats.py OUT_DIR.

Reads OUT_DIR/quantiles.csv, dofs.csv and correlation_<A|B>.csv (written by the command)
and writes OUT_DIR/figures/: distributions.png (angle CDF per DoF, A vs B), speeds.png
(speed CDF per DoF), spectra.png (velocity power share per band), correlation.png (DoF
correlation matrices and their difference). Exit codes: 0 written, 2 bad input, 3 no
matplotlib.
"""
import csv
import math
import os
import sys


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def grid(n):
    cols = min(6, n)
    return int(math.ceil(n / cols)), cols


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = sys.argv[1]
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"plot_motion_stats.py: matplotlib is not available ({e})", file=sys.stderr)
        return 3
    try:
        quant = read_csv(os.path.join(out, "quantiles.csv"))
        dofs = read_csv(os.path.join(out, "dofs.csv"))
        corr = {}
        for s in "AB":
            p = os.path.join(out, f"correlation_{s}.csv")
            if os.path.exists(p):
                corr[s] = read_csv(p)
    except OSError as e:
        print(f"plot_motion_stats.py: {e}", file=sys.stderr)
        return 2
    fig_dir = os.path.join(out, "figures")
    os.makedirs(fig_dir, exist_ok=True)
    colors = {"A": "tab:blue", "B": "tab:orange"}
    u = [i / 100.0 for i in range(101)]

    # Quantile rows: source, dof, kind, q0..q100.
    by_kind = {}
    for r in quant[1:]:
        by_kind.setdefault(r[2], {}).setdefault(r[1], {})[r[0]] = [float(v) for v in r[3:]]
    for kind, fname, label in (("angle_deg", "distributions.png", "angle (deg)"),
                               ("speed_deg_s", "speeds.png", "speed (deg/s)")):
        per_dof = by_kind.get(kind, {})
        names = list(per_dof.keys())
        if not names:
            continue
        rows, cols = grid(len(names))
        fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.0 * rows), squeeze=False)
        for k, name in enumerate(names):
            ax = axes[k // cols][k % cols]
            for src, q in per_dof[name].items():
                ax.plot(q, u, color=colors.get(src, "k"), lw=1.2, label=src)
            ax.set_title(name, fontsize=8)
            ax.tick_params(labelsize=6)
        for k in range(len(names), rows * cols):
            axes[k // cols][k % cols].axis("off")
        axes[0][0].legend(fontsize=6)
        fig.suptitle(f"CDF of {label} per DoF (A blue, B orange)", fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, fname), dpi=110)
        plt.close(fig)

    # Spectra: band shares per DoF, A and B side by side.
    header = dofs[0]
    bands = [h for h in header if h.startswith("band_")]
    first = header.index(bands[0]) if bands else -1
    if bands:
        per_dof = {}
        for r in dofs[1:]:
            per_dof.setdefault(r[1], {})[r[0]] = [float(v) for v in r[first:first + len(bands)]]
        names = list(per_dof.keys())
        rows, cols = grid(len(names))
        fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.0 * rows), squeeze=False)
        x = list(range(len(bands)))
        for k, name in enumerate(names):
            ax = axes[k // cols][k % cols]
            srcs = sorted(per_dof[name].keys())
            w = 0.8 / max(1, len(srcs))
            for i, src in enumerate(srcs):
                ax.bar([v + i * w for v in x], per_dof[name][src], width=w, color=colors.get(src, "k"))
            ax.set_title(name, fontsize=8)
            ax.set_xticks(x)
            ax.set_xticklabels([b[5:].replace("_hz", "") for b in bands], fontsize=5, rotation=45)
            ax.tick_params(labelsize=6)
        for k in range(len(names), rows * cols):
            axes[k // cols][k % cols].axis("off")
        fig.suptitle("velocity power share per band (Hz, lower edge)", fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, "spectra.png"), dpi=110)
        plt.close(fig)

    # Correlation matrices.
    if corr:
        mats = {}
        for s, rows_ in corr.items():
            mats[s] = ([r[0] for r in rows_[1:]], [[float(v) for v in r[1:]] for r in rows_[1:]])
        panels = list(mats.keys())
        if "A" in mats and "B" in mats and mats["A"][0] == mats["B"][0]:
            names = mats["A"][0]
            diff = [[b - a for a, b in zip(ra, rb)] for ra, rb in zip(mats["A"][1], mats["B"][1])]
            mats["B - A"] = (names, diff)
            panels.append("B - A")
        fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.8), squeeze=False)
        for k, p in enumerate(panels):
            names, m = mats[p]
            ax = axes[0][k]
            im = ax.imshow(m, vmin=-1, vmax=1, cmap="RdBu_r")
            ax.set_xticks(range(len(names)))
            ax.set_yticks(range(len(names)))
            ax.set_xticklabels(names, fontsize=5, rotation=90)
            ax.set_yticklabels(names, fontsize=5)
            ax.set_title(p, fontsize=9)
            fig.colorbar(im, ax=ax, fraction=0.046)
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, "correlation.png"), dpi=110)
        plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
