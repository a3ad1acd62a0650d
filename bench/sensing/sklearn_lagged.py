#!/usr/bin/env python3
"""The scikit-learn baseline of bench_sensing_heldout: RandomForestRegressor with
defaults (random_state 1) on plain lagged current/voltage features, leave one
waveform out, the same frames smalab scores (every marker tracked, finite
features). Usage: sklearn_lagged.py NAME=OUT_DIR ...  Prints one line per held-out
waveform: 'sklearn <group> <tip_rmse_mm> <tip_max_mm> <frames>'."""
import csv
import math
import sys

import numpy as np
from sklearn.ensemble import RandomForestRegressor

LAGS_S = [0.0, 0.1, 0.2, 0.5, 1.0]


def group_of(name):
    n = name.lower()
    for key, g in (("step", "step"), ("sin", "sine"), ("trap", "trapezoid")):
        if key in n:
            return g
    return name


def read_signals(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return head, data


def read_tips(path):
    tips = {}
    with open(path) as f:
        r = csv.DictReader(f)
        for row in r:
            k = int(row["frame"])
            tips.setdefault(k, []).append((int(row["marker"]), float(row["x_mm"]), float(row["y_mm"])))
    out = {}
    for k, ms in tips.items():
        ms.sort()
        if all(math.isfinite(x) and math.isfinite(y) for _, x, y in ms):
            out[k] = (ms[-1][1], ms[-1][2])
    return out


def features(head, data):
    t = data[:, head.index("time_s")]
    cols = [head.index("current_A")] + list(range(head.index("current_A") + 1, len(head)))
    X = []
    for lag in LAGS_S:
        for c in cols:
            X.append(np.interp(t - lag, t, data[:, c]))
    return np.column_stack(X)


def main():
    recs = []
    for arg in sys.argv[1:]:
        name, out = arg.split("=", 1)
        head, data = read_signals(out + "/signals.csv")
        tips = read_tips(out + "/markers.csv")
        X = features(head, data)
        frames = data[:, head.index("frame")].astype(int)
        cur = data[:, head.index("current_A")]
        keep = [i for i, k in enumerate(frames)
                if k in tips and np.all(np.isfinite(X[i])) and abs(cur[i]) >= 1e-3]
        Y = np.array([tips[frames[i]] for i in keep])
        recs.append((group_of(name), X[keep], Y))
    for g in sorted({r[0] for r in recs}, key=[r[0] for r in recs].index):
        Xtr = np.vstack([r[1] for r in recs if r[0] != g])
        Ytr = np.vstack([r[2] for r in recs if r[0] != g])
        Xte = np.vstack([r[1] for r in recs if r[0] == g])
        Yte = np.vstack([r[2] for r in recs if r[0] == g])
        rf = RandomForestRegressor(random_state=1).fit(Xtr, Ytr)
        e = np.hypot(*(rf.predict(Xte) - Yte).T)
        print("sklearn %s %.4f %.4f %d" % (g, math.sqrt(np.mean(e * e)), e.max(), len(e)))


if __name__ == "__main__":
    main()
