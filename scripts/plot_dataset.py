#!/usr/bin/env python3
"""Figures of a dataset card (PNG, written atomically into DIR/figures/).

    /usr/bin/python3 scripts/plot_dataset.py DATASET_DIR

Reads DATASET_DIR/card.json (written by `fingertrack dataset build` / `dataset card`) and draws
  occlusion.png       missing % per marker, one bar group per split
  hidden_at_once.png  frames with k markers hidden at once, per split
  coverage.png        angle coverage per DoF (share of the limit range with frames), per split
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save(fig, path):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)


def grouped_bars(ax, labels, series, ylabel):
    n = max(1, len(series))
    width = 0.8 / n
    for i, (name, values) in enumerate(series):
        xs = [x + (i - (n - 1) / 2) * width for x in range(len(labels))]
        ax.bar(xs, values, width, label=name)
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.legend()


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_dataset.py DATASET_DIR")
    root = sys.argv[1]
    with open(os.path.join(root, "card.json")) as f:
        card = json.load(f)
    out = os.path.join(root, "figures")
    os.makedirs(out, exist_ok=True)
    splits = card["splits"]
    if not splits:
        return
    markers = [m["name"] for m in splits[0]["markers"]]
    fig, ax = plt.subplots(figsize=(max(6, len(markers) * 0.5), 4))
    grouped_bars(ax, markers, [(s["split"], [m["missing_percent"] for m in s["markers"]]) for s in splits], "missing %")
    ax.set_title(card["name"] + ": occlusion per marker")
    save(fig, os.path.join(out, "occlusion.png"))

    fig, ax = plt.subplots(figsize=(6, 4))
    for s in splits:
        total = max(1, s["frames"])
        ax.plot(range(len(s["hidden_at_once"])), [100.0 * v / total for v in s["hidden_at_once"]], marker="o", label=s["split"])
    ax.set_xlabel("markers hidden at once")
    ax.set_ylabel("% of frames")
    ax.set_title(card["name"] + ": hidden at once")
    ax.legend()
    save(fig, os.path.join(out, "hidden_at_once.png"))

    with_dofs = [s for s in splits if s["dofs"]]
    if with_dofs:
        dofs = [d["name"] for d in with_dofs[0]["dofs"]]
        fig, ax = plt.subplots(figsize=(max(6, len(dofs) * 0.35), 4))
        grouped_bars(ax, dofs, [(s["split"], [100.0 * d["coverage"] for d in s["dofs"]]) for s in with_dofs], "coverage % of limit range")
        ax.set_title(card["name"] + ": angle coverage per DoF")
        save(fig, os.path.join(out, "coverage.png"))


if __name__ == "__main__":
    main()
