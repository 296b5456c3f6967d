#!/usr/bin/python3
"""Training curve of a fingertrack model: plot_training.py LOG.csv OUT.png [--title T].

LOG.csv is a trainer log (epoch, train_loss, val_loss, val_rmse_<unit>, val_rmse_<report
unit>, lr, seconds). Left: train / val loss (log scale); right: val RMSE in the report unit
(cm or degrees) with the learning rate. Exit codes: 0 written, 2 bad input, 3 no matplotlib.
"""
import argparse
import csv
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("log")
    ap.add_argument("out")
    ap.add_argument("--title", default="")
    args = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"plot_training.py: matplotlib is not available ({e})", file=sys.stderr)
        return 3
    try:
        with open(args.log, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        print(f"plot_training.py: {args.log}: {e}", file=sys.stderr)
        return 2
    if len(rows) < 2 or len(rows[0]) < 7:
        print(f"plot_training.py: {args.log}: expected a header and at least one epoch",
              file=sys.stderr)
        return 2
    header = rows[0]
    try:
        data = [[float(v) for v in r] for r in rows[1:] if r]
    except ValueError as e:
        print(f"plot_training.py: {args.log}: {e}", file=sys.stderr)
        return 2
    col = {name: i for i, name in enumerate(header)}
    epoch = [r[0] for r in data]
    report = header[4]  # val_rmse_cm or val_rmse_deg
    unit = report.rsplit("_", 1)[-1]

    fig, (ax_loss, ax_rmse) = plt.subplots(1, 2, figsize=(11, 4))
    ax_loss.plot(epoch, [r[col["train_loss"]] for r in data], label="train")
    ax_loss.plot(epoch, [r[col["val_loss"]] for r in data], label="val")
    best = min(range(len(data)), key=lambda i: data[i][col["val_loss"]])
    ax_loss.axvline(epoch[best], color="grey", linestyle=":", label=f"best (epoch {int(epoch[best])})")
    ax_loss.set_yscale("log")
    ax_loss.set_xlabel("epoch")
    ax_loss.set_ylabel("MSE (normalized units)")
    ax_loss.legend()
    ax_loss.grid(True, which="both", alpha=0.3)

    ax_rmse.plot(epoch, [r[4] for r in data], color="C1", label=f"val RMSE ({unit})")
    ax_rmse.set_xlabel("epoch")
    ax_rmse.set_ylabel(f"val RMSE ({unit})")
    ax_rmse.grid(True, alpha=0.3)
    ax_lr = ax_rmse.twinx()
    ax_lr.plot(epoch, [r[col["lr"]] for r in data], color="C2", linestyle="--", label="lr")
    ax_lr.set_yscale("log")
    ax_lr.set_ylabel("learning rate")
    lines = ax_rmse.get_lines() + ax_lr.get_lines()
    ax_rmse.legend(lines, [l.get_label() for l in lines])
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    # The caller passes a temporary name; the format cannot come from its extension.
    fig.savefig(args.out, format="png", dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
