#!/usr/bin/env python3
"""How much of a long occlusion is predictable at all? A bound for the temporal scenario.

Trains two small sequence models on the same data, inputs and masks, and scores the hidden
markers under 0-3 s occlusion events on the test split:
  causal   GRU -> dense head (what the runtime can run: it sees the past only);
  bidir    bidirectional GRU -> dense head (an offline gap filler: it also sees the future,
           including where the hidden marker reappears).
A causal model has strictly less information than the bidirectional one, so the
bidirectional figure is (up to training noise) a floor for any causal predictor of this
data. This is a research measurement, not part of the toolkit: fingertrack's own trainer and
`evaluate` produce the product figures.

Simplifications against `fingertrack evaluate --scenario temporal-0-3s` (stated in the
output): hand frame from the session's truth pose (the tracker aligns on visible markers);
per marker, visible gaps Exp(mean 3 s) and occlusions U(0, 3) s; where fewer than 3 markers
would stay visible, the back-of-hand markers are kept. Targets only where a marker was truly
seen (as in training).

  /usr/bin/python3 scripts/experiments/occlusion_floor.py DATASET_DIR [--steps 2000]
"""
import argparse
import math
import os
import sys
import time
import tomllib

import h5py
import numpy as np
import torch

MAX_OCC_S, MEAN_VIS_S, MIN_VISIBLE = 3.0, 3.0, 3


def quat_to_R(q):  # (w, x, y, z) -> [T, 3, 3]
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def load_split(root, split):
    with open(os.path.join(root, "manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    out = []
    for s in manifest["sessions"]:
        if s["split"] != split:
            continue
        with h5py.File(os.path.join(root, s["file"]), "r") as h:
            p_W = h["markers/p_W"][:].astype(np.float64)
            vis = h["markers/visible"][:].astype(bool)
            X = h["truth/X_WH"][:].astype(np.float64)
            fps = float(h.attrs["fps"])
        R = quat_to_R(X[:, 3:7])
        p_H = np.einsum("tji,tmj->tmi", R, p_W - X[:, None, 0:3])  # R^T (p - t)
        vis &= np.isfinite(p_H).all(-1)
        p_H[~vis] = 0.0
        out.append((p_H.astype(np.float32), vis))
    if not out:
        sys.exit(f"{root}: no '{split}' sessions in manifest.toml")
    return out, fps


def temporal_mask(T, M, fps, rng):
    """True = hidden by the scenario. Per marker: visible Exp(mean) then hidden U(0, max)."""
    hide = np.zeros((T, M), bool)
    for m in range(M):
        t = rng.exponential(MEAN_VIS_S) * rng.random()  # start anywhere in a cycle
        while t < T / fps:
            d = rng.uniform(0.0, MAX_OCC_S)
            hide[int(t * fps):int(min(T / fps, t + d) * fps), m] = True
            t += d + rng.exponential(MEAN_VIS_S)
    low = (~hide).sum(1) < MIN_VISIBLE
    hide[low, :3] = False  # keep the back-of-hand markers where too few stay visible
    return hide


def held(p, vis_in, fps, cap=2.0, reverse=False):
    """Per frame and marker: the position when last seen (next seen when reverse) and the
    time since (until) then, capped; zeros / the cap before the first sighting."""
    T, M = vis_in.shape
    pos = np.zeros_like(p)
    dt = np.full((T, M), cap, np.float32)
    last_t, last_p = np.full(M, -1e9), np.zeros((M, 3), np.float32)
    order = range(T - 1, -1, -1) if reverse else range(T)
    for t in order:
        v = vis_in[t]
        last_t[v], last_p[v] = t, p[t, v]
        dt[t] = np.minimum(np.abs(t - last_t) / fps, cap)
        seen = dt[t] < cap
        pos[t, seen] = last_p[seen]
    return pos, dt


def time_since_seen(vis_in, fps, cap=2.0):
    return held(np.zeros(vis_in.shape + (3,), np.float32), vis_in, fps, cap)[1]


def make_inputs(p_H, vis_in, fps, mean, std, anchors):
    """[positions (0 hidden), mask, time since seen]; anchors >= 1 adds each marker's last
    seen position, anchors = 2 also its next seen position and the time until it (offline)."""
    T = len(p_H)
    parts = [((p_H - mean) / std * vis_in[..., None]).reshape(T, -1), vis_in.astype(np.float32)]
    pos, dt = held(p_H, vis_in, fps)
    parts.append(dt)
    if anchors >= 1:
        parts.append(((pos - mean) / std * (dt < 2.0)[..., None]).reshape(T, -1))
    if anchors >= 2:
        pos, dt = held(p_H, vis_in, fps, reverse=True)
        parts += [((pos - mean) / std * (dt < 2.0)[..., None]).reshape(T, -1), dt]
    return np.concatenate(parts, 1).astype(np.float32)


def interpolation_rmse(sessions, fps, seed):
    """Offline baseline: hand-frame linear interpolation between the last and next sighting."""
    rng = np.random.default_rng(seed)
    se, n = 0.0, 0
    for p_H, vis in sessions:
        hide = temporal_mask(len(p_H), vis.shape[1], fps, rng)
        v_in = vis & ~hide
        a, da = held(p_H, v_in, fps, cap=1e9)
        b, db = held(p_H, v_in, fps, cap=1e9, reverse=True)
        w = (da / np.maximum(da + db, 1e-9))[..., None]
        known_a, known_b = (da < 1e8)[..., None], (db < 1e8)[..., None]
        y = np.where(known_a & known_b, (1 - w) * a + w * b, np.where(known_a, a, b))
        sel = hide & vis
        se += ((y - p_H) ** 2).sum(-1)[sel].sum()
        n += sel.sum()
    return 100 * math.sqrt(se / n)


class Net(torch.nn.Module):
    def __init__(self, n_in, n_out, hidden, head, bidirectional):
        super().__init__()
        self.gru = torch.nn.GRU(n_in, hidden, batch_first=True, bidirectional=bidirectional)
        layers, prev = [], hidden * (2 if bidirectional else 1)
        for w in head:
            layers += [torch.nn.Linear(prev, w), torch.nn.ReLU()]
            prev = w
        layers.append(torch.nn.Linear(prev, n_out))
        self.head = torch.nn.Sequential(*layers)

    def forward(self, x):
        return self.head(self.gru(x)[0])


def batches(sessions, fps, mean, std, length, batch, rng, anchors):
    while True:
        xs, ys, ws = [], [], []
        for _ in range(batch):
            p_H, vis = sessions[rng.integers(len(sessions))]
            t0 = rng.integers(0, len(p_H) - length)
            p, v = p_H[t0:t0 + length], vis[t0:t0 + length]
            hide = temporal_mask(length, v.shape[1], fps, rng) if rng.random() < 0.8 else \
                np.zeros_like(v)
            v_in = v & ~hide
            xs.append(make_inputs(p, v_in, fps, mean, std, anchors))
            ys.append(((p - mean) / std).reshape(length, -1))
            w = np.where(hide & v, 1.0, np.where(v, 0.1, 0.0))  # hidden & known: 1, visible 0.1
            ws.append(np.repeat(w, 3, 1))
        yield (torch.tensor(np.stack(xs)), torch.tensor(np.stack(ys), dtype=torch.float32),
               torch.tensor(np.stack(ws), dtype=torch.float32))


def score(net, sessions, fps, mean, std, seed, anchors):
    """Hidden-marker 3D RMSE (cm) over markers hidden by the scenario and truly seen, and its
    breakdown by time since occlusion."""
    rng = np.random.default_rng(seed)
    se, n = 0.0, 0
    bins = np.zeros((4, 2))  # [0, 0.3), [0.3, 1), [1, 2), [2, 3) s: squared error sum, count
    net.eval()
    with torch.no_grad():
        for p_H, vis in sessions:
            hide = temporal_mask(len(p_H), vis.shape[1], fps, rng)
            v_in = vis & ~hide
            x = torch.tensor(make_inputs(p_H, v_in, fps, mean, std, anchors))[None]
            y = net(x)[0].numpy().reshape(len(p_H), -1, 3) * std + mean
            err2 = ((y - p_H) ** 2).sum(-1)  # m^2
            sel = hide & vis
            se += err2[sel].sum()
            n += sel.sum()
            tss = time_since_seen(v_in, fps, cap=10.0)
            for k, (a, b) in enumerate([(0, 0.3), (0.3, 1), (1, 2), (2, 3.1)]):
                s = sel & (tss >= a) & (tss < b)
                bins[k] += [err2[s].sum(), s.sum()]
    net.train()
    return 100 * math.sqrt(se / n), [100 * math.sqrt(a / max(b, 1)) for a, b in bins], int(n)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dataset")
    ap.add_argument("--steps", type=int, default=2000, help="training batches per model")
    ap.add_argument("--models", default="causal,bidir,causal-last,bidir-ends",
                    help="causal | bidir (inputs: positions, mask, time since seen) | causal-last "
                         "(+ last seen position) | bidir-ends (+ last and next seen positions)")
    ap.add_argument("--hidden", type=int, default=128)
    ap.add_argument("--length", type=int, default=256)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(a.seed)
    train, fps = load_split(a.dataset, "train")
    val, _ = load_split(a.dataset, "val")
    test, _ = load_split(a.dataset, "test")
    # Per marker: the mean and std of the visible train positions.
    mean = np.stack([np.concatenate([p[v[:, m], m] for p, v in train]).mean(0) for m in range(9)])
    std = np.stack([np.maximum(np.concatenate([p[v[:, m], m] for p, v in train]).std(0), 0.005)
                    for m in range(9)])
    mean, std = mean.astype(np.float32), std.astype(np.float32)
    M = train[0][1].shape[1]
    print(f"{a.dataset}: {len(train)} train / {len(val)} val / {len(test)} test sessions, "
          f"{M} markers, {fps:g} Hz; occlusions U(0, {MAX_OCC_S:g}) s, visible gaps Exp({MEAN_VIS_S:g} s)")
    print(f"interpolation (offline: linear in the hand frame between the last and next "
          f"sighting): test hidden-marker 3D RMSE {interpolation_rmse(test, fps, a.seed):.2f} cm",
          flush=True)
    kinds = {"causal": (False, 0), "bidir": (True, 0), "causal-last": (False, 1),
             "bidir-ends": (True, 2)}
    for name in a.models.split(","):
        if name not in kinds:
            sys.exit(f"--models: unknown model '{name}' (valid: {', '.join(kinds)})")
        bidir, anchors = kinds[name]
        rng = np.random.default_rng(a.seed)
        n_in = 5 * M + (3 * M if anchors >= 1 else 0) + (4 * M if anchors >= 2 else 0)
        net = Net(n_in, 3 * M, a.hidden, [200, 200], bidir)
        opt = torch.optim.Adam(net.parameters(), lr=1e-3)
        gen = batches(train, fps, mean, std, a.length, 32, rng, anchors)
        t0, best, best_state = time.time(), float("inf"), None
        for step in range(1, a.steps + 1):
            x, y, w = next(gen)
            loss = (w * (net(x) - y) ** 2).sum() / w.sum()
            opt.zero_grad()
            loss.backward()
            opt.step()
            if step % 200 == 0 or step == a.steps:
                v, _, _ = score(net, val, fps, mean, std, 7, anchors)
                if v < best:
                    best, best_state = v, {k: t.clone() for k, t in net.state_dict().items()}
                print(f"  {name}: step {step}, {time.time() - t0:.0f} s, loss {loss.item():.3f}, "
                      f"val hidden RMSE {v:.2f} cm (best {best:.2f})", flush=True)
        net.load_state_dict(best_state)
        rmse, by_bin, n = score(net, test, fps, mean, std, a.seed, anchors)
        print(f"{name}: test hidden-marker 3D RMSE {rmse:.2f} cm over {n} values; by time since "
              f"occlusion [0,0.3) {by_bin[0]:.2f}, [0.3,1) {by_bin[1]:.2f}, [1,2) {by_bin[2]:.2f}, "
              f"[2,3] {by_bin[3]:.2f} cm ({step} steps)", flush=True)


if __name__ == "__main__":
    main()
