#!/usr/bin/python3
"""Garbage frames for a session file, and a check of what `fingertrack track` made of them.

  garbage_session.py make IN.h5 OUT.h5 [--scatter 0.05] [--spikes 2000] [--seed 1]
      OUT: IN with a fraction of frames whose markers are all scattered over a 4 m box
      around the hand (claimed visible), and single markers set to +-1e6..1e30 m (claimed
      visible). Truth and everything else unchanged.
  garbage_session.py check PRED.h5
      PRED: written by `fingertrack track --h5`. Prints the frames with a predicted angle
      outside the limits of the session's hand model, the largest excess, and NaN counts.

Needs h5py and numpy (Debian: python3-h5py).
"""
import argparse
import shutil
import sys
import tomllib

import h5py
import numpy as np


def make(args):
    shutil.copyfile(args.inp, args.out)
    rng = np.random.default_rng(args.seed)
    with h5py.File(args.out, "r+") as f:
        p = f["markers/p_W"][...]
        vis = f["markers/visible"][...]
        T, M, _ = p.shape
        scattered = rng.choice(T, size=int(round(args.scatter * T)), replace=False)
        for t in scattered:
            centre = np.nanmean(np.where(vis[t, :, None] > 0, p[t], np.nan), axis=0)
            if not np.all(np.isfinite(centre)):
                centre = np.zeros(3)
            p[t] = centre + rng.uniform(-2.0, 2.0, size=(M, 3))
            vis[t] = 1
        flat = rng.choice(T * M, size=args.spikes, replace=False)
        for i in flat:
            t, m = divmod(int(i), M)
            mag = 10.0 ** rng.uniform(6.0, 30.0, size=3)
            p[t, m] = np.sign(rng.uniform(-1, 1, size=3)) * mag
            vis[t, m] = 1
        f["markers/p_W"][...] = p.astype(np.float32)
        f["markers/visible"][...] = vis
    print(f"{args.out}: {T} frames, {len(scattered)} scattered, {args.spikes} single markers "
          f"at 1e6..1e30 m")


def limits_of(hand_model_text):
    model = tomllib.loads(hand_model_text)
    lim = {}
    for b in model.get("bone", []):
        for axis, (lo, hi) in zip(b.get("dofs", []), b.get("limits_deg", [])):
            lim[f"{b['name']}.{axis}"] = (lo, hi)
    return lim


def attr_text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def check(args):
    with h5py.File(args.pred, "r") as f:
        names = [attr_text(n) for n in f.attrs["joint_names"]]
        lim = limits_of(attr_text(f.attrs["hand_model"]))
        a = np.degrees(f["pred/angles"][...].astype(np.float64))
        p = f["markers/p_W"][...]
        filled = f["pred/filled"][...] if "pred/filled" in f else None
    lo = np.array([lim[n][0] for n in names])
    hi = np.array([lim[n][1] for n in names])
    posed = np.all(np.isfinite(a), axis=1)
    excess = np.maximum(lo - a, a - hi)
    excess = np.where(np.isfinite(excess), excess, 0.0)
    # 1e-3 deg: the float rounding of a clamped angle is not "outside".
    outside = np.any(excess > 1e-3, axis=1)
    beyond180 = np.any(np.abs(np.where(np.isfinite(a), a, 0.0)) > 180.0, axis=1)
    nan_angles = int(np.sum(np.isnan(a[posed]))) if posed.any() else 0
    nan_filled = 0
    if filled is not None:
        nan_filled = int(np.sum(~np.isfinite(p[filled > 0])))
    print(f"{args.pred}: {a.shape[0]} frames, {int(posed.sum())} with a pose; "
          f"{int(outside.sum())} frames with an angle outside the hand model's limits "
          f"(largest excess {excess.max():.1f} deg, largest |angle| "
          f"{np.nanmax(np.abs(a)) if posed.any() else 0:.1f} deg), {int(beyond180.sum())} beyond "
          f"180 deg; NaN: {nan_angles} angles, {nan_filled} filled marker coordinates")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("make")
    m.add_argument("inp")
    m.add_argument("out")
    m.add_argument("--scatter", type=float, default=0.05)
    m.add_argument("--spikes", type=int, default=2000)
    m.add_argument("--seed", type=int, default=1)
    c = sub.add_parser("check")
    c.add_argument("pred")
    args = ap.parse_args()
    make(args) if args.cmd == "make" else check(args)


if __name__ == "__main__":
    sys.exit(main())
