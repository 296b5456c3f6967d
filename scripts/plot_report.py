#!/usr/bin/env python3
"""Figures of a `fingertrack evaluate` report folder (PNG, written atomically into figures/).

    /usr/bin/python3 scripts/plot_report.py REPORT_DIR

Reads the CSV tables the evaluation wrote and draws (one panel per scenario):
  joint_error_per_joint.png   joint RMSE per joint, every method with joints (scenarios none,
                              temporal-0-3s, recorded when present, else the first)
  time_since_occlusion.png    hidden-marker RMSE vs time since occlusion, all methods
                              (temporal and recorded scenarios)
  cdf_markers.png             CDF of the hidden-marker 3D error, all methods
  cdf_joints.png              CDF of the joint angle error, methods with joints
"""
import csv
import os
import sys
from collections import OrderedDict, defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    """The rows of the first dataset (with --shifted sets the tables hold every dataset's rows,
    the in-distribution one first; the figures are of that one)."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [r for r in rows if r.get("dataset") == rows[0].get("dataset")] if rows else rows


def fnum(s):
    return float(s) if s not in ("", None) else float("nan")


def save(fig, out_dir, name):
    path = os.path.join(out_dir, name)
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return name


def by(rows, *keys):
    groups = OrderedDict()
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    return groups


def grid(n):
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 3.8 * rows), squeeze=False,
                             constrained_layout=True)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat)[:n]


def preferred(scenarios, wanted):
    """The wanted scenarios that are present, else the first one."""
    chosen = [s for s in wanted if s in scenarios]
    return chosen or scenarios[:1]


def plot_joints_per_joint(rows, out_dir, written):
    rows = [r for r in rows if r["frames"] == "all" and r["group"] == "joint"]
    groups = by(rows, "scenario")
    scenarios = preferred([k[0] for k in groups], ["none", "temporal-0-3s", "recorded"])
    if not scenarios:
        return
    fig, axes = grid(len(scenarios))
    for ax, scenario in zip(axes, scenarios):
        srows = groups[(scenario,)]
        methods = by(srows, "method")
        joints = list(OrderedDict((r["name"], None) for r in srows))
        width = 0.8 / max(1, len(methods))
        for i, ((method,), mrows) in enumerate(methods.items()):
            val = {r["name"]: fnum(r["rmse_deg"]) for r in mrows}
            xs = [j + (i - (len(methods) - 1) / 2) * width for j in range(len(joints))]
            ax.bar(xs, [val.get(n, float("nan")) for n in joints], width, label=method)
        ax.set_xticks(range(len(joints)))
        ax.set_xticklabels(joints, rotation=60, ha="right", fontsize=7)
        ax.set_ylabel("joint RMSE (deg)")
        ax.set_title("Joint error per joint, %s" % scenario)
        ax.legend(fontsize=6)
    written.append(save(fig, out_dir, "joint_error_per_joint.png"))


def plot_time_since(rows, out_dir, written):
    groups = by(rows, "scenario")
    scenarios = [k[0] for k in groups
                 if sum(int(r["count"]) for r in groups[k]) > 0
                 and (k[0].startswith("temporal") or k[0] == "recorded")]
    if not scenarios:
        return
    fig, axes = grid(len(scenarios))
    for ax, scenario in zip(axes, scenarios):
        for (method,), mrows in by(groups[(scenario,)], "method").items():
            pts = [(fnum(r["from_s"]), fnum(r["rmse_cm"])) for r in mrows if int(r["count"]) > 0]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=".", label=method)
        ax.set_xlabel("time since occlusion (s, bin start)")
        ax.set_ylabel("hidden-marker 3D RMSE (cm)")
        ax.set_yscale("log")
        ax.set_title("Error vs time since occlusion, %s" % scenario)
        ax.legend(fontsize=6)
    written.append(save(fig, out_dir, "time_since_occlusion.png"))


def plot_cdfs(rows, out_dir, written):
    for quantity, kind, unit in (("marker_cm", "markers", "hidden-marker 3D error (cm)"),
                                 ("joint_deg", "joints", "joint error (deg)")):
        groups = by([r for r in rows if r["quantity"] == quantity], "scenario")
        scenarios = [k[0] for k in groups]
        if not scenarios:
            continue
        fig, axes = grid(len(scenarios))
        for ax, scenario in zip(axes, scenarios):
            for (method,), mrows in by(groups[(scenario,)], "method").items():
                ax.plot([fnum(r["value"]) for r in mrows], [fnum(r["quantile"]) for r in mrows],
                        label=method)
            ax.set_xlabel(unit)
            ax.set_ylabel("fraction of samples")
            ax.set_xscale("symlog", linthresh=0.1)
            ax.set_title("Error CDF, %s" % scenario)
            ax.legend(fontsize=6)
        written.append(save(fig, out_dir, "cdf_%s.png" % kind))


def main(argv):
    if len(argv) != 2:
        sys.stderr.write("usage: plot_report.py REPORT_DIR\n")
        return 2
    report = argv[1]
    if not os.path.isdir(report):
        sys.stderr.write("plot_report.py: %s is not a folder\n" % report)
        return 2
    out_dir = os.path.join(report, "figures")
    os.makedirs(out_dir, exist_ok=True)
    written = []
    plot_joints_per_joint(read_csv(os.path.join(report, "joints.csv")), out_dir, written)
    plot_time_since(read_csv(os.path.join(report, "time_since_occlusion.csv")), out_dir, written)
    plot_cdfs(read_csv(os.path.join(report, "cdf.csv")), out_dir, written)
    print("plot_report.py: %d figures in %s" % (len(written), out_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
