#!/usr/bin/env python3
"""Is a prior shift observable from the markers? For every test frame of each dataset, the
training frames whose markers are nearest (per finger, in the hand frame) and how far their
joint angles are from the test frame's true angles.

usage: scripts/marker_neighbours.py --train DATASET [--split test] [--markers recorded|fk]
           [--layout pavllo|middle-phalanx|glove13] [--radius-mm 2] [--report DATASET=report.json]
           DATASET...

--markers recorded: the session's markers as the runtime's joint net sees them: aligned
  (Kabsch) on the back-of-hand markers onto the training hand model's rest positions. Frames
  where a finger's marker or an alignment marker is hidden are left out for that finger.
--markers fk: markers computed from the TRUE angles with the training hand model's forward
  kinematics (one hand for every subject, no noise, no placement jitter): what the layout could
  tell at best. --layout adds virtual markers to the pavllo2018 skeleton (fk only):
  middle-phalanx = a marker on each long finger's middle phalanx over the DIP (`model check`'s
  best added marker); glove13 = qualisys-glove13's second marker per finger (proximal phalanx,
  the little finger's middle phalanx).

Per finger (its own markers against its own DoFs; the thumb's two markers against its 6 DoFs)
and per dataset it reports, over the test frames (angles in deg RMS over the finger's DoFs,
then over frames):
  nn mm       median distance to the nearest training frame's markers (stacked finger markers)
  nn deg      the nearest training frame's angle error (a 1-nearest-neighbour predictor)
  in r        share of test frames with at least one training frame within --radius-mm
  spread deg  mean over those training frames of their angle distance to the test frame's
              truth (how far apart poses are that the markers put within r), RMS over frames
  mean deg    error of the mean angles of the training frames within r (the best per-frame
              guess from the training data given the markers to within r)
  best deg    the closest training pose in angle among those within r (whether the training
              data holds the test pose at all)
  model deg   the model's RMSE over the same DoFs, from an evaluate report.json (--report)

--pred DIR (with `track --h5` outputs DIR/<dataset folder>-<session>.h5): also, per frame and
finger, the model's angles are moved (damped minimum-norm Gauss-Newton, inside the joint
limits) until the finger's markers are where they were seen, and the table gives the model's
error, how far its pose put the markers from where they were (max over the finger's markers),
the error of that nearest same-marker pose and how far it moved. What is left is the part of
the model's error that the markers cannot show (it lies along the poses they do not tell
apart); --hand says which hand the poses are computed with: true (the session's subject shape
from --subjects and marker placements measured on the truth; targets are the noise-free
markers of the true pose), fused (the hand `fuse` calibrated, from the session's
.fusion.json; targets are the recorded markers aligned on the back of the hand), fitted
(`model fit`'s TOML per session, --fitted) or template. "hand resid" is how far that hand puts
the finger markers from the recorded ones at the TRUE angles (median; about 0.8 mm, the
simulated noise, for the true hand: the check that these kinematics are the simulator's).
--choose-gate-on DATASET (with --pred): per frame and long finger, take the projection instead
of the model's angles where the model's marker miss exceeds tau (or blend them on a linear ramp
lo..hi); tau, lo / hi and a constant-weight control (no signal) are chosen by the all-DoF RMSE
on DATASET's --gate-split (default val) and then reported on the datasets, with ratios over the
first dataset (list the in-distribution one first). --gate-miss-mm adds fixed thresholds;
--gate-signal relative gates on the miss over its session and finger median instead.
Needs numpy, scipy, h5py (/usr/bin/python3 on the project's machine).
"""
import argparse
import math
import os
import sys
import tomllib

import h5py
import numpy as np
from scipy.spatial import cKDTree

FINGERS = ["index", "middle", "ring", "pinky", "thumb"]


def read_manifest(ds):
    path = os.path.join(ds, "manifest.toml")
    with open(path, "rb") as f:
        m = tomllib.load(f)
    return [(os.path.join(ds, s["file"]), s.get("split", "")) for s in m["sessions"]]


def euler_xyz(deg):
    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        if axis == 0:
            return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        if axis == 1:
            return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    a = np.radians(deg)
    return rot(0, a[0]) @ rot(1, a[1]) @ rot(2, a[2])


class Hand:
    """The hand model's kinematics, as libs/hand (hand_config.cpp, kinematics.h): a bone's
    rotation is parent * rest (Euler XYZ) * one axis rotation per DoF in listed order."""

    def __init__(self, text):
        t = tomllib.loads(text)
        self.bones, self.dofs = [], []
        index, R_H, p_H = {}, [], []
        for b in t["bone"]:
            bone = {"name": b["name"], "parent": -1, "finger": b.get("finger", ""),
                    "R_rest": np.eye(3), "offset": np.zeros(3), "dofs": []}
            if "parent" in b:
                par = index[b["parent"]]
                bone["parent"] = par
                if not bone["finger"]:
                    bone["finger"] = self.bones[par]["finger"]
                if "offset" in b:
                    bone["offset"] = np.array(b["offset"], float)
                else:
                    bone["offset"] = R_H[par].T @ (np.array(b["position_H"], float) - p_H[par])
                if "rest_euler_deg" in b:
                    assert b.get("rest_euler_order", "XYZ").upper() == "XYZ"
                    bone["R_rest"] = euler_xyz(b["rest_euler_deg"])
                lims = (np.radians(b["limits_deg"]) if "limits_deg" in b
                        else np.array(b.get("limits", []), float))
                for i, ax in enumerate(b.get("dofs", [])):
                    bone["dofs"].append(("xyz".index(ax), len(self.dofs)))
                    self.dofs.append({"name": b["name"] + "." + ax, "finger": bone["finger"],
                                      "lo": lims[i][0], "hi": lims[i][1]})
                R_H.append(R_H[par] @ bone["R_rest"])
                p_H.append(p_H[par] + R_H[par] @ bone["offset"])
            else:
                R_H.append(np.eye(3))
                p_H.append(np.zeros(3))
            index[b["name"]] = len(self.bones)
            self.bones.append(bone)
        self.index = index
        self.markers = []
        for m in t["marker"]:
            b = index[m["bone"]]
            p = (np.array(m["position"], float) if "position" in m
                 else R_H[b].T @ (np.array(m["position_H"], float) - p_H[b]))
            self.markers.append({"name": m["name"], "bone": b, "p_B": p,
                                 "alignment": bool(m.get("alignment", False)),
                                 "finger": self.bones[b]["finger"]})

    def scaled(self, palm_length, palm_width, finger_factor):
        """A copy with the palm bones and root markers palm-scaled (along pavllo2018's [shape]
        length and width axes) and each finger's phalanges scaled by finger_factor(finger):
        HandModel::with_shape and fuse's make_geometry both build hands this way."""
        import copy
        out = copy.deepcopy(self)
        L, W = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
        palm = lambda v: v + (palm_length - 1) * v.dot(L) * L + (palm_width - 1) * v.dot(W) * W
        for b in out.bones:
            if b["parent"] < 0:
                continue
            if out.bones[b["parent"]]["parent"] < 0:
                b["offset"] = palm(b["offset"])
            else:
                b["offset"] = b["offset"] * finger_factor(b["finger"])
        for m in out.markers:
            if out.bones[m["bone"]]["parent"] < 0:
                m["p_B"] = palm(m["p_B"])
        return out

    def with_shape(self, length_scale, width_scale, finger_scale):
        """A copy scaled as HandModel::with_shape (libs/hand/src/hand_shape.cpp)."""
        return self.scaled(length_scale, width_scale,
                           lambda f: length_scale * finger_scale.get(f, 1.0))

    def bone_frames(self, angles, bone):
        """[N, 3] origin and [N, 3, 3] rotation of one bone in H."""
        pts = self.points_H(angles, [(bone, np.zeros(3))] + [(bone, e) for e in np.eye(3)])
        o = pts[:, 0]
        return o, np.stack([pts[:, 1] - o, pts[:, 2] - o, pts[:, 3] - o], axis=-1)

    def points_H(self, angles, points):
        """angles [N, J] radians; points: [(bone index, p_B)] -> [N, len(points), 3] in H."""
        n = angles.shape[0]
        R = [None] * len(self.bones)
        p = [None] * len(self.bones)
        for i, b in enumerate(self.bones):
            if b["parent"] < 0:
                R[i] = np.broadcast_to(np.eye(3), (n, 3, 3))
                p[i] = np.zeros((n, 3))
                continue
            Rp, pp = R[b["parent"]], p[b["parent"]]
            p[i] = pp + Rp @ b["offset"]
            Ri = Rp @ b["R_rest"]
            for axis, k in b["dofs"]:
                c, s = np.cos(angles[:, k]), np.sin(angles[:, k])
                A = np.zeros((n, 3, 3))
                A[:, axis, axis] = 1.0
                u, v = (axis + 1) % 3, (axis + 2) % 3
                A[:, u, u] = c
                A[:, u, v] = -s
                A[:, v, u] = s
                A[:, v, v] = c
                Ri = Ri @ A
            R[i] = Ri
        return np.stack([p[b] + np.einsum("nij,j->ni", R[b], q) for b, q in points], axis=1)


def layout_points(hand, layout):
    """The finger markers of a layout on this skeleton: [(finger, bone, p_B)]."""
    pts = [(m["finger"], m["bone"], m["p_B"]) for m in hand.markers if not m["alignment"]]
    if layout == "pavllo":
        return pts
    for f in ["index", "middle", "ring", "pinky"]:
        if layout == "middle-phalanx":  # over the DIP, 10 mm dorsal (-x) of the middle phalanx
            b2, b3 = hand.index[f + "2"], hand.index[f + "3"]
            pts.append((f, b2, np.array([-0.01, 0.0, hand.bones[b3]["offset"][2]])))
        elif layout == "glove13":  # configs/hand/qualisys-glove13.toml's *_middle markers
            where = {"index": ("index1", 0.0286), "middle": ("middle1", 0.034),
                     "ring": ("ring1", 0.033), "pinky": ("pinky2", 0.006)}[f]
            pts.append((f, hand.index[where[0]], np.array([-0.01, 0.0, where[1]])))
        else:
            sys.exit(f"unknown --layout {layout}")
    return pts


def kabsch_H(p_W, vis, align_idx, template_H):
    """p_W [N, M, 3] -> markers in the hand frame, aligned on the alignment markers (as
    libs/runtime/src/object_space.cpp); frames without all alignment markers are NaN."""
    A = p_W[:, align_idx, :].astype(float)
    ok = vis[:, align_idx].all(axis=1) & np.isfinite(A).all(axis=(1, 2))
    src = template_H[align_idx]
    cs = src.mean(axis=0)
    cd = np.where(ok[:, None], np.nan_to_num(A).mean(axis=1), 0.0)
    H = np.einsum("ki,nkj->nij", src - cs, np.nan_to_num(A) - cd[:, None, :])
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("nji,nkj->nik", Vt, U)))
    D = np.zeros((len(d), 3, 3))
    D[:, 0, 0] = 1
    D[:, 1, 1] = 1
    D[:, 2, 2] = d
    R = np.einsum("nji,njk,nlk->nil", Vt, D, U)  # dst = R src + t
    t = cd - np.einsum("nij,j->ni", R, cs)
    p_H = np.einsum("nji,nmj->nmi", R, p_W.astype(float) - t[:, None, :])
    p_H[~ok] = np.nan
    p_H[~vis.astype(bool)] = np.nan
    return p_H


def load(ds, split, hand, layout, mode):
    """-> dict finger -> (features [N, 3k], angles [N, d]) of one dataset's split."""
    feats, angs = {}, {}
    pts = layout_points(hand, layout)
    align_idx = [i for i, m in enumerate(hand.markers) if m["alignment"]]
    template_H = hand.points_H(np.zeros((1, len(hand.dofs))),
                               [(m["bone"], m["p_B"]) for m in hand.markers])[0]
    files = [f for f, s in read_manifest(ds) if split in ("all", s)]
    if not files:
        sys.exit(f"{ds}: no session in split '{split}'")
    for path in files:
        with h5py.File(path, "r") as h:
            names = [n.decode() for n in h.attrs["joint_names"]]
            if names != [d["name"] for d in hand.dofs]:
                sys.exit(f"{path}: joint names differ from the hand model's")
            q = h["truth/angles"][:].astype(float)
            if mode == "fk":
                P = hand.points_H(q, [(b, p) for _, b, p in pts])
            else:
                mnames = [n.decode() for n in h.attrs["marker_names"]]
                if mnames != [m["name"] for m in hand.markers]:
                    sys.exit(f"{path}: marker names differ from the hand model's")
                P = kabsch_H(h["markers/p_W"][:], h["markers/visible"][:], align_idx, template_H)
                P = P[:, [i for i, m in enumerate(hand.markers) if not m["alignment"]], :]
        for f in FINGERS:
            cols = [i for i, (ff, _, _) in enumerate(pts) if ff == f]
            dofs = [k for k, d in enumerate(hand.dofs) if d["finger"] == f]
            x = P[:, cols, :].reshape(len(q), -1)
            keep = np.isfinite(x).all(axis=1)
            feats.setdefault(f, []).append(x[keep])
            angs.setdefault(f, []).append(q[keep][:, dofs])
    return {f: (np.concatenate(feats[f]), np.concatenate(angs[f])) for f in FINGERS}


def rms_deg(diff):
    """[..., d] radians -> RMS over the last axis, degrees."""
    return np.degrees(np.sqrt(np.mean(diff ** 2, axis=-1)))


def analyse(train, test, radius, k_max):
    """train / test: (features, angles) of one finger -> per-test-frame arrays."""
    xt, qt = train
    x, q = test
    tree = cKDTree(xt)
    d1, i1 = tree.query(x, k=1)
    dk, ik = tree.query(x, k=k_max, distance_upper_bound=radius)
    inside = np.isfinite(dk)
    covered = inside[:, 0]
    out = {"nn_m": d1, "nn_deg": rms_deg(qt[i1] - q), "covered": covered}
    safe = np.where(inside[covered], ik[covered], 0)
    w = inside[covered].astype(float)
    qn = qt[safe]                                   # [n, k, d]
    dist = rms_deg(qn - q[covered][:, None, :])     # [n, k]
    cnt = np.maximum(w.sum(axis=1), 1.0)
    out["ball_deg"] = np.sqrt((w * dist ** 2).sum(axis=1) / cnt)
    out["mean_deg"] = rms_deg((w[:, :, None] * qn).sum(axis=1) / cnt[:, None] - q[covered])
    out["best_deg"] = np.where(w > 0, dist, np.inf).min(axis=1) if len(w) else np.zeros(0)
    out["count"] = w.sum(axis=1)
    return out


def model_rmse(report, dof_names):
    """The model's (tracker) RMSE over these DoFs, scenario none, from an evaluate report."""
    import json
    with open(report) as f:
        r = json.load(f)
    for x in r["results"]:
        if x["method"] == "model (tracker)" and x["scenario"] == "none":
            pd = x["joints"]["all_frames"]["per_dof"]
            return math.sqrt(np.mean([pd[n]["rmse"] ** 2 for n in dof_names]))
    return float("nan")


def quat_to_R(q):
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


def subjects_of(paths):
    out = {}
    for p in paths:
        with open(p, "rb") as f:
            for s in tomllib.load(f).get("subjects", []):
                out[s["name"]] = (s.get("length_scale", 1.0), s.get("width_scale", 1.0),
                                  s.get("finger_scale", {}))
    return out


def session_hand(template, h, shape):
    """The session's true hand: the subject's shape and each finger marker's placement (the
    median over the frames of its observed position in its bone's frame, in the TRUE hand
    frame). Returns (hand, placement residual median m)."""
    hand = template.with_shape(*shape)
    q = h["truth/angles"][:].astype(float)
    X = h["truth/X_WH"][:].astype(float)
    p_W = h["markers/p_W"][:].astype(float)
    vis = h["markers/visible"][:].astype(bool)
    p_H = np.einsum("nji,nmj->nmi", quat_to_R(X[:, 3:]), p_W - X[:, None, :3])
    resid = []
    for i, m in enumerate(hand.markers):
        if m["alignment"]:
            continue
        o, R = hand.bone_frames(q, m["bone"])
        p_B = np.einsum("nji,nj->ni", R, p_H[:, i] - o)[vis[:, i]]
        m["p_B"] = np.median(p_B, axis=0)
        resid.append(np.linalg.norm(p_B - m["p_B"], axis=1))
    return hand, float(np.median(np.concatenate(resid)))


def fused_hand(template, path):
    """The hand `fuse` calibrated for a session (its .fusion.json beside the .h5), built as
    libs/fusion/src/calibration_setup.cpp's make_geometry: palm bones and root markers
    palm-scaled, phalanges scaled per finger, marker offsets added in the bone frame."""
    import json
    with open(path[:-3] + ".fusion.json") as f:
        c = json.load(f)["calibration"]
    if not c.get("ran") or c.get("scale_mode") != "finger":
        sys.exit(f"{path}: fuse's calibration did not run in 'finger' scale mode")
    out = template.scaled(c["palm_scale"]["length"], c["palm_scale"]["width"],
                          lambda f: c["scales"][f])
    for m, d in zip(out.markers, c["marker_offsets_mm"]):
        m["p_B"] = m["p_B"] + 1e-3 * np.array(d)
    return out


def project(hand, q0, target, dofs, points, lo, hi, iters=20, eps=1e-6, damping=2e-3,
            max_step=0.2):
    """Minimum-norm Gauss-Newton from q0 (only the DoFs `dofs` move) onto the poses whose
    `points` are at `target` [N, K, 3]; stays inside [lo, hi]. -> (q, residual [N] m)."""
    q = q0.copy()
    for _ in range(iters):
        m = hand.points_H(q, points)
        r = (target - m).reshape(len(q), -1)
        J = np.empty((len(q), r.shape[1], len(dofs)))
        for c, k in enumerate(dofs):
            dq = np.zeros(q.shape[1])
            dq[k] = eps
            J[:, :, c] = ((hand.points_H(q + dq, points) - hand.points_H(q - dq, points))
                          .reshape(len(q), -1) / (2 * eps))
        # Damped minimum-norm step J^T (J J^T + l^2 I)^-1 r, at most max_step per DoF: the
        # undamped one runs off along nearly singular directions when a target is out of reach.
        JJ = np.einsum("nik,njk->nij", J, J) + damping ** 2 * np.eye(J.shape[1])
        step = np.einsum("nki,nk->ni", J, np.linalg.solve(JJ, r[:, :, None])[:, :, 0])
        q[:, dofs] = np.clip(q[:, dofs] + np.clip(step, -max_step, max_step), lo, hi)
    res = np.linalg.norm(target - hand.points_H(q, points), axis=2).max(axis=1)
    return q, res


def project_rows(a, template, subjects, ds, split):
    """Project the model's angles of one dataset's split (--pred): per group ('long', 'thumb')
    lists over finger and session of per-frame arrays: the model's and the projection's angle
    errors [n, d], the model's marker miss [n] and the projection's residual [n] (m)."""
    rows = {}
    for path, s in read_manifest(ds):
        if s != split:
            continue
        pred = os.path.join(a.pred, os.path.basename(ds.rstrip("/")) + "-" + os.path.basename(path))
        if not os.path.exists(pred):
            sys.exit(f"{pred}: missing (track --h5 of {path})")
        with h5py.File(path, "r") as h, h5py.File(pred, "r") as p:
            subj = h.attrs["subject"].decode()
            q = h["truth/angles"][:].astype(float)[::a.stride]
            qp = p["pred/angles"][:].astype(float)[::a.stride]
            if a.hand == "true":
                if subj not in subjects:
                    sys.exit(f"{path}: subject {subj} is in none of --subjects")
                hand, resid = session_hand(template, h, subjects[subj])
            else:  # the recorded markers, aligned on the back-of-hand markers
                if a.hand == "template":
                    hand = template
                elif a.hand == "fused":
                    hand = fused_hand(template, path)
                else:
                    fitted = os.path.join(a.fitted, os.path.basename(pred)[:-3] + ".toml")
                    with open(fitted) as f:
                        hand = Hand(f.read())
                    if [d["name"] for d in hand.dofs] != [d["name"] for d in template.dofs]:
                        sys.exit(f"{fitted}: DoFs differ from the sessions'")
                resid = float("nan")
                align_idx = [i for i, m in enumerate(hand.markers) if m["alignment"]]
                rest = hand.points_H(np.zeros((1, len(hand.dofs))),
                                     [(m["bone"], m["p_B"]) for m in hand.markers])[0]
                seen_H = kabsch_H(h["markers/p_W"][::a.stride], h["markers/visible"][::a.stride],
                                  align_idx, rest)
                # how well this hand explains the recorded finger markers at the true angles
                fin = [i for i, m in enumerate(hand.markers) if not m["alignment"]]
                e = np.linalg.norm(hand.points_H(q, [(hand.markers[i]["bone"], hand.markers[i]["p_B"])
                                                     for i in fin]) - seen_H[:, fin], axis=2)
                resid = float(np.nanmedian(e))
        for gname, fs in (("long", ["index", "middle", "ring", "pinky"]), ("thumb", ["thumb"])):
            for f in fs:
                dofs = [k for k, d in enumerate(hand.dofs) if d["finger"] == f]
                idx = [i for i, m in enumerate(hand.markers)
                       if not m["alignment"] and m["finger"] == f]
                pts = [(hand.markers[i]["bone"], hand.markers[i]["p_B"]) for i in idx]
                keep = np.isfinite(qp[:, dofs]).all(axis=1)  # no frame the tracker held
                if a.hand == "true":
                    target = hand.points_H(q[keep], pts)
                else:
                    keep &= np.isfinite(seen_H[:, idx]).all(axis=(1, 2))
                    target = seen_H[keep][:, idx]
                qt, qpf = q[keep], qp[keep]
                start = qt.copy()
                start[:, dofs] = qpf[:, dofs]
                merr = np.linalg.norm(hand.points_H(start, pts) - target, axis=2).max(axis=1)
                lo = np.array([hand.dofs[k]["lo"] for k in dofs])
                hi = np.array([hand.dofs[k]["hi"] for k in dofs])
                qs, res = project(hand, start, target, dofs, pts, lo, hi, a.iterations)
                r = rows.setdefault(gname, {"e_model": [], "e_proj": [], "merr": [], "moved": [],
                                            "res": [], "resid": [], "sig": []})
                r["e_model"].append(qpf[:, dofs] - qt[:, dofs])
                r["e_proj"].append(qs[:, dofs] - qt[:, dofs])
                r["merr"].append(merr)
                # the gate's signal, in the gate grid's unit (mm; relative: 10 = the median)
                r["sig"].append(merr if a.gate_signal == "miss" else
                                1e-2 * merr / max(np.median(merr), 1e-9))
                r["moved"].append(rms_deg(qs[:, dofs] - qpf[:, dofs]))
                r["res"].append(res)
            r["resid"].append(np.array([resid]))
    if "long" not in rows or "thumb" not in rows:
        sys.exit(f"{ds}: no frame of split '{split}' with the markers seen")
    return rows


def gated_all_deg(rows, w_of_miss):
    """All 26 DoFs, RMSE deg: per frame and long finger the angles (1 - w) * model + w *
    projection with w = w_of_miss(the model's marker miss, m); the thumb as predicted."""
    L, T = rows["long"], rows["thumb"]
    ss = sum(float(np.sum(e ** 2)) for e in T["e_model"])
    n = sum(e.size for e in T["e_model"])
    for em, ep, m in zip(L["e_model"], L["e_proj"], L["sig"]):
        w = w_of_miss(m)[:, None]
        ss += float(np.sum(((1 - w) * em + w * ep) ** 2))
        n += em.size
    return math.degrees(math.sqrt(ss / n))


def hard_gate(tau_mm):
    return lambda m: (m > tau_mm * 1e-3).astype(float)


def ramp_gate(lo_mm, hi_mm):
    return lambda m: np.clip((m - lo_mm * 1e-3) / ((hi_mm - lo_mm) * 1e-3), 0.0, 1.0)


def miss_signal_stats(rows):
    """How much the gate's signal says about the net's error, per frame and long finger:
    Spearman rank correlation, the share of frames with the net beyond 10 deg and the median
    signal (gate unit) with the net within / beyond 10 deg."""
    from scipy.stats import spearmanr
    sig = np.concatenate(rows["long"]["sig"]) * 1e3
    err = rms_deg(np.concatenate(rows["long"]["e_model"]))
    big = err > 10.0
    med = lambda v: f"{np.median(v):.1f}" if len(v) else "-"
    return (f"{spearmanr(sig, err)[0]:.2f}", f"{100 * big.mean():.0f} %",
            f"{med(sig[~big])} / {med(sig[big])}")


def choose_gates(rows):
    """On these rows, the lowest all-DoF RMSE of: a hard threshold (0.5 mm grid, 0-60 mm), a
    linear ramp (weight 0 at lo, 1 at hi; 1 mm grid) and, as the control that uses no signal, one
    constant weight for every frame (0.05 grid)."""
    hard = min(np.arange(0.0, 60.01, 0.5), key=lambda t: gated_all_deg(rows, hard_gate(t)))
    grid = np.arange(0.0, 60.01, 1.0)
    ramp = min(((lo, hi) for lo in grid for hi in grid if hi > lo),
               key=lambda g: gated_all_deg(rows, ramp_gate(*g)))
    const = min(np.arange(0.0, 1.001, 0.05),
                key=lambda c: gated_all_deg(rows, lambda m: 0 * m + c))
    return float(hard), (float(ramp[0]), float(ramp[1])), float(const)


def projection_table(a, template, datasets):
    """For the model's predictions (--pred): how much of its error the markers could see."""
    subjects = subjects_of(a.subjects)
    gates = []
    u = ((lambda v: f"{v:g} mm") if a.gate_signal == "miss" else
         (lambda v: f"{v / 10:g} x median"))  # the gate grid's unit, see project_rows
    if a.choose_gate_on:
        rows = project_rows(a, template, subjects, a.choose_gate_on, a.gate_split)
        hard, ramp, const = choose_gates(rows)
        print(f"# gate on the model's marker miss ({a.gate_signal}, {a.hand} hand), chosen on "
              f"{a.choose_gate_on} split {a.gate_split}: all 26 DoFs net "
              f"{gated_all_deg(rows, lambda m: 0 * m):.2f}, projection "
              f"{gated_all_deg(rows, lambda m: 0 * m + 1):.2f}, hard tau = {u(hard)} "
              f"{gated_all_deg(rows, hard_gate(hard)):.2f}, ramp {u(ramp[0])}..{u(ramp[1])} "
              f"{gated_all_deg(rows, ramp_gate(*ramp)):.2f}, constant weight {const:g} "
              f"{gated_all_deg(rows, lambda m: 0 * m + const):.2f} deg; signal vs net error: "
              "rank corr %s, net > 10 deg %s, median signal net within / beyond 10 deg %s"
              % miss_signal_stats(rows))
        print("# val curve, hard tau: deg | " + ", ".join(
            f"{u(t)}: {gated_all_deg(rows, hard_gate(t)):.2f}" for t in (0, 2, 4, 6, 8, 10, 12, 14,
                                                                      16, 18, 20, 25, 30, 40, 60)))
        gates = [(f"hard {u(hard)}", hard_gate(hard)),
                 (f"ramp {u(ramp[0])}..{u(ramp[1])}", ramp_gate(*ramp)),
                 (f"constant {const:g} (no signal)", lambda m: 0 * m + const)]
    gates += [(f"hard {u(t)}", hard_gate(t)) for t in a.gate_miss_mm]
    print()
    print(f"# projection of the model's angles (--pred {a.pred}, every {a.stride}. frame) onto the "
          "poses that put the finger's markers where "
          + ("the true pose puts them (the session's true hand)" if a.hand == "true" else
             f"they were recorded ({a.hand} hand, markers aligned on the back of the hand)"))
    print("| data | fingers | frames | hand resid mm | model deg | model's marker error mm "
          "| same-marker pose deg | moved deg | left residual: median, share > --converged-mm |")
    print("|---|---|---|---|---|---|---|---|---|")
    gated = []
    for ds in datasets:
        rows = project_rows(a, template, subjects, ds, a.split)
        name = os.path.basename(ds.rstrip("/"))
        for gname, r in rows.items():
            c = {k: np.concatenate(v) for k, v in r.items()}
            c["model"], c["proj"] = rms_deg(c["e_model"]), rms_deg(c["e_proj"])
            rms = lambda v: math.sqrt(np.mean(v ** 2))
            ok = c["res"] < a.converged_mm * 1e-3
            print(f"| {name} | {gname} | {len(c['model'])} | "
                  f"{1e3 * np.max(c['resid']):.1f} | {rms(c['model']):.1f} | "
                  f"{1e3 * np.median(c['merr']):.1f} (p90 {1e3 * np.quantile(c['merr'], 0.9):.1f}) | "
                  f"{rms(c['proj']):.1f} | {rms(c['moved']):.1f} | "
                  f"{1e3 * np.median(c['res']):.2f} mm, {100 * (1 - ok.mean()):.1f} % |")
        # All DoFs, the long fingers projected and the thumb as predicted (its two markers
        # leave it nearly singular: projecting it amplifies the noise, see the thumb row).
        print(f"| {name} | all 26 (long projected, thumb as predicted) | | | "
              f"{gated_all_deg(rows, lambda m: 0 * m):.1f} | | "
              f"{gated_all_deg(rows, lambda m: 0 * m + 1):.1f} | | |")
        miss = np.concatenate(rows["long"]["sig"])
        gated.append((name, gated_all_deg(rows, lambda m: 0 * m),
                      gated_all_deg(rows, lambda m: 0 * m + 1),
                      [(gated_all_deg(rows, g), float(np.mean(g(miss)))) for _, g in gates],
                      miss_signal_stats(rows)))
        sys.stdout.flush()
    if not gates:
        return
    # Ratios over the first dataset's figure of the same method (the in-distribution split).
    ref = gated[0]
    print()
    print(f"# all 26 DoFs, deg (x = over {ref[0]} of the same method); gated: per frame and long "
          "finger the projection where the model's marker miss exceeds tau (ramp: weight 0 at "
          "lo, 1 at hi), thumb as predicted; share = mean projection weight")
    print("| data | net | projection | " + " | ".join(g for g, _ in gates) +
          " | signal vs net error: rank corr, net > 10 deg, median signal net <= / > 10 deg |")
    print("|---|---|---|" + "---|" * (len(gates) + 1))
    for name, net, proj, gs, st in gated:
        x = lambda v, r: f"{v:.2f}" if name == ref[0] else f"{v:.2f} ({v / r:.2f}x)"
        print(f"| {name} | {x(net, ref[1])} | {x(proj, ref[2])} | " + " | ".join(
            f"{x(v, ref[3][i][0])}, {100 * w:.0f} %" for i, (v, w) in enumerate(gs)) +
              " | " + ", ".join(st) + " |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--train", required=True, help="dataset whose train split is the prior")
    ap.add_argument("--split", default="test", help="split of the test datasets (default test)")
    ap.add_argument("--markers", choices=["recorded", "fk"], default="recorded")
    ap.add_argument("--layout", choices=["pavllo", "middle-phalanx", "glove13"], default="pavllo")
    ap.add_argument("--radius-mm", type=float, default=2.0)
    ap.add_argument("--max-neighbours", type=int, default=256)
    ap.add_argument("--fingers", default="long,thumb",
                    help="rows: 'long' (index..pinky pooled), 'thumb', or finger names")
    ap.add_argument("--report", action="append", default=[],
                    help="DATASET=report.json: the model's per-DoF RMSE on that dataset")
    ap.add_argument("--pred", help="folder of `track --h5` outputs named DATASET-SESSION.h5: "
                    "also project the model's angles onto the true markers' poses")
    ap.add_argument("--subjects", action="append", default=[],
                    help="simulator recipe(s) whose [[subjects]] give the sessions' hand shapes "
                    "(with --pred)")
    ap.add_argument("--converged-mm", type=float, default=0.1,
                    help="--pred: a projection counts when every marker is within this")
    ap.add_argument("--hand", choices=["true", "fused", "fitted", "template"], default="true",
                    help="--pred: project with the session's true hand onto its true markers "
                    "(true), or onto the recorded markers with the hand `fuse` calibrated for the "
                    "session (fused: its .fusion.json), with `model fit`'s (fitted: --fitted DIR/"
                    "<dataset folder>-<session>.toml) or with the template (template)")
    ap.add_argument("--fitted", help="--hand fitted: folder of `model fit` outputs")
    ap.add_argument("--stride", type=int, default=1, help="--pred: every N-th frame")
    ap.add_argument("--iterations", type=int, default=20, help="--pred: Gauss-Newton steps")
    ap.add_argument("--no-neighbours", action="store_true", help="only the --pred table")
    ap.add_argument("--choose-gate-on", metavar="DATASET",
                    help="--pred: choose, on DATASET's --gate-split, the marker-miss threshold "
                    "(and linear ramp) above which a frame's long finger takes the projection "
                    "instead of the model's angles; then report it on the datasets")
    ap.add_argument("--gate-split", default="val", help="--choose-gate-on's split (default val)")
    ap.add_argument("--gate-signal", choices=["miss", "relative"], default="miss",
                    help="--pred: gate on the marker miss in mm (miss) or on the miss over its "
                    "median in the session and finger (relative; --gate-miss-mm 10 = the median)")
    ap.add_argument("--gate-miss-mm", type=float, action="append", default=[],
                    help="--pred: also report this fixed threshold (repeatable)")
    ap.add_argument("datasets", nargs="+")
    a = ap.parse_args()
    if a.layout != "pavllo" and a.markers != "fk":
        sys.exit("--layout needs --markers fk (the recordings have the pavllo2018 markers)")
    with h5py.File(read_manifest(a.train)[0][0], "r") as h:
        hand = Hand(h.attrs["hand_model"].decode())
    if a.pred:
        projection_table(a, hand, a.datasets)
    if a.no_neighbours:
        return
    reports = dict(r.split("=", 1) for r in a.report)
    train = load(a.train, "train", hand, a.layout, a.markers)
    print(f"# train: {a.train} (train split), markers {a.markers}, layout {a.layout}, "
          f"r = {a.radius_mm:g} mm; training frames per finger "
          + ", ".join(f"{f} {len(train[f][0])}" for f in FINGERS))
    groups = []
    for g in a.fingers.split(","):
        groups.append((g, ["index", "middle", "ring", "pinky"] if g == "long" else [g]))
    print("| data | fingers | frames | nn mm | nn deg | in r | spread deg | mean deg | best deg "
          "| model deg |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for ds in a.datasets:
        test = load(ds, a.split, hand, a.layout, a.markers)
        for gname, fs in groups:
            res = [analyse(train[f], test[f], a.radius_mm * 1e-3, a.max_neighbours) for f in fs]
            cat = {k: np.concatenate([r[k] for r in res]) for k in res[0]}
            rms = lambda k: f"{math.sqrt(np.mean(cat[k] ** 2)):.1f}" if len(cat[k]) else "-"
            dofs = [d["name"] for d in hand.dofs if d["finger"] in fs]
            mdeg = model_rmse(reports[ds], dofs) if ds in reports else float("nan")
            print(f"| {os.path.basename(ds.rstrip('/'))} | {gname} | {len(cat['nn_m'])} | "
                  f"{1e3 * np.median(cat['nn_m']):.1f} | {rms('nn_deg')} | "
                  f"{100 * cat['covered'].mean():.0f} % | {rms('ball_deg')} | {rms('mean_deg')} | "
                  f"{rms('best_deg')} | {mdeg:.1f} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
