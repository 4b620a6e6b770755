"""Quick Python evaluation of an LC-Net checkpoint on sequences (used for the ablation):
for each query, retrieve the top-k database frames by global cosine, re-rank with the head, keep
the best. Ground truth: a database frame within 4 m exists (database: frames older than the
exclusion window). F1max over the top-1 score threshold, recall@1, yaw error of correct matches."""
import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lcnet_data import Sequence, wrap  # noqa: E402
from lcnet_model import LcNet  # noqa: E402


def evaluate(model, seq, topk=10, pos_dist=4.0, exclude_s=30.0):
    with torch.no_grad():
        f, g = [], []
        for b in range(0, len(seq), 64):
            fb, gb = model.describe(torch.from_numpy(seq.images[b:b + 64].astype(np.float32)))
            f.append(fb); g.append(gb)
        f, g = torch.cat(f), torch.cat(g)
        scores, correct, has_loop, yaw_err = [], [], [], []
        for q in range(len(seq)):
            db = np.nonzero(seq.stamps < seq.stamps[q] - exclude_s)[0]
            if len(db) == 0:
                continue
            d = np.linalg.norm(seq.pos[db, :2] - seq.pos[q, :2], axis=1)
            cos = (g[db] @ g[q]).numpy()
            cand = db[np.argsort(-cos, kind="stable")[:topk]]
            n = len(cand)
            logit, cs = model.head(f[q:q + 1].expand(n, -1, -1), f[cand], g[q:q + 1].expand(n, -1), g[cand])
            best = int(torch.argmax(logit[:, 0]))
            m = cand[best]
            scores.append(torch.sigmoid(logit[best, 0]).item())
            ok = np.linalg.norm(seq.pos[m, :2] - seq.pos[q, :2]) < pos_dist
            correct.append(ok)
            has_loop.append(d.min() < pos_dist)
            if ok:
                yaw = np.arctan2(cs[best, 1].item(), cs[best, 0].item())
                yaw_err.append(abs(wrap(yaw - seq.rel_yaw(q, m))))
    scores, correct, has_loop = np.array(scores), np.array(correct), np.array(has_loop)
    f1max = 0.0
    for t in np.unique(scores):
        acc = scores >= t
        tp = np.sum(acc & correct)
        fp = np.sum(acc & ~correct)
        fn = np.sum(has_loop) - tp
        if tp > 0:
            p, r = tp / (tp + fp), tp / (tp + fn)
            f1max = max(f1max, 2 * p * r / (p + r))
    r1 = np.sum(correct & has_loop) / max(1, np.sum(has_loop))
    return dict(queries=len(scores), loops=int(np.sum(has_loop)), f1max=float(f1max), recall1=float(r1),
                yaw_med_deg=float(np.degrees(np.median(yaw_err))) if yaw_err else float("nan"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--data", nargs="+", required=True)
    a = ap.parse_args()
    torch.set_num_threads(1)
    ck = torch.load(a.checkpoint)
    model = LcNet(ck["meta"]["rings"], ck["meta"]["sectors"])
    model.load_state_dict(ck["state"])
    model.eval()
    for p in a.data:
        r = evaluate(model, Sequence(p))
        print("%-28s %-16s queries %4d loops %4d F1max %.3f recall@1 %.3f yaw-err median %.2f deg" % (
            os.path.basename(a.checkpoint), os.path.basename(p.rstrip("/")), r["queries"], r["loops"],
            r["f1max"], r["recall1"], r["yaw_med_deg"]), flush=True)


if __name__ == "__main__":
    main()
