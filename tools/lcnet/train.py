"""Train LC-Net on sequences written by lvi_lcnet_dataset (see reproduce.sh).

Losses (the paper's two heads): L = L_ce + λ·L_reg with
  L_ce  = binary cross-entropy of the overlap logit against the label (distance < 4 m),
  L_reg = mean over positive pairs of ||(cos ŷ, sin ŷ) − (cos y, sin y)||², y the true yaw.
--no-ce / --no-reg drop one of them (the Table II ablation).
Deterministic: fixed seeds, torch.use_deterministic_algorithms(True), one thread.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lcnet_data import BalancedPairSampler, PairSampler, Sequence, wrap  # noqa: E402
from lcnet_model import LcNet  # noqa: E402


def mine_hard_negatives(model, seqs, stride, topk=10, neg_dist=10.0, gap_s=30.0):
    """The detector's own mistakes: for every stride-th frame q of each sequence, the global-cosine
    top-k among frames more than gap_s away in time, re-ranked by the head (as LcNetDetector
    does); the best-scoring candidate farther than neg_dist [m] becomes a hard negative (q, m)."""
    model.eval()
    out = []
    with torch.no_grad():
        for si, s in enumerate(seqs):
            f, g = [], []
            for b in range(0, len(s), 128):
                fb, gb = model.describe(torch.from_numpy(s.images[b:b + 128].astype(np.float32)))
                f.append(fb); g.append(gb)
            f, g = torch.cat(f), torch.cat(g)
            cos = (g @ g.T).numpy()
            far_t = np.abs(s.stamps[:, None] - s.stamps[None, :]) > gap_s
            cos[~far_t] = -np.inf
            for q in range(0, len(s), stride):
                if not far_t[q].any():
                    continue
                cand = np.argsort(-cos[q], kind="stable")[:topk]
                cand = cand[np.isfinite(cos[q, cand])]
                n = len(cand)
                logit, _ = model.head(f[q:q + 1].expand(n, -1, -1), f[cand], g[q:q + 1].expand(n, -1), g[cand])
                for k in np.argsort(-logit[:, 0].numpy(), kind="stable"):
                    m = int(cand[k])
                    if np.linalg.norm(s.pos[m, :2] - s.pos[q, :2]) > neg_dist:
                        out.append((si, q, m))
                        break
    return out


def make_meta(a, rings, sectors, nparams, seqs, log):
    meta = dict(rings=rings, sectors=sectors, parameters=nparams, data=[s.name for s in seqs],
                epochs=a.epochs, steps_per_epoch=a.steps, batch_pairs=a.batch, lr=a.lr, decay=a.decay,
                reg_weight=a.reg_weight, use_ce=not a.no_ce, use_reg=not a.no_reg, seed=a.seed,
                torch=torch.__version__, log=log)
    if a.init:
        meta["init"] = os.path.basename(a.init)
    if a.tunnel_frac >= 0.0:
        meta.update(tunnel_frac=a.tunnel_frac, hard_frac=a.hard_frac, mine_every=a.mine_every,
                    mine_stride=a.mine_stride)
    return meta


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", nargs="+", required=True, help="sequence folders")
    ap.add_argument("--out", required=True, help="checkpoint (.pt)")
    ap.add_argument("--epochs", type=int, default=24)
    ap.add_argument("--steps", type=int, default=40, help="steps per epoch")
    ap.add_argument("--batch", type=int, default=32, help="pairs per step")
    # The paper: 5e-4 decaying by 0.98 per epoch over 280 epochs; we train ~24 short epochs on a
    # shared CPU, so start 4x higher (same decay).
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--decay", type=float, default=0.98)
    ap.add_argument("--reg-weight", type=float, default=1.0)
    ap.add_argument("--no-ce", action="store_true")
    ap.add_argument("--no-reg", action="store_true")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--init", default="", help="start from this checkpoint's weights (fine-tuning)")
    # Issue #7 (tunnel): sequence-group balancing and hard-negative mining; off by default, so the
    # default run is the shipped model's recipe, step for step.
    ap.add_argument("--tunnel-frac", type=float, default=-1.0,
                    help="draw this fraction of the pairs from the tunnel sequences (< 0: plain sampler)")
    ap.add_argument("--hard-frac", type=float, default=0.0, help="fraction of negatives from the mined pool")
    ap.add_argument("--mine-every", type=int, default=0, help="re-mine hard negatives every N epochs (0: never)")
    ap.add_argument("--mine-stride", type=int, default=2, help="mine with every k-th frame as a query")
    ap.add_argument("--save-every", type=int, default=0,
                    help="also write OUT.epNN.pt every N epochs (0: only the final checkpoint)")
    a = ap.parse_args()

    torch.set_num_threads(1)
    torch.manual_seed(a.seed)
    torch.use_deterministic_algorithms(True)
    rng = np.random.RandomState(a.seed)

    seqs = [Sequence(p) for p in a.data]
    rings, sectors = seqs[0].rings, seqs[0].sectors
    assert all(s.rings == rings and s.sectors == sectors for s in seqs)
    if a.tunnel_frac >= 0.0:
        sampler = BalancedPairSampler(seqs, rng, tunnel_frac=a.tunnel_frac, hard_frac=a.hard_frac)
    else:
        sampler = PairSampler(seqs, rng)
    print("data: %s; %d frames; %s" % (" ".join(s.name for s in seqs), sum(len(s) for s in seqs),
                                       sampler.summary()), flush=True)
    val = PairSampler(seqs, np.random.RandomState(a.seed + 1000)).batch(256)

    model = LcNet(rings, sectors)
    if a.init:
        model.load_state_dict(torch.load(a.init)["state"])
    nparams = sum(p.numel() for p in model.parameters())
    print("parameters: %d" % nparams, flush=True)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, a.decay)
    t0 = time.time()
    log = []
    for ep in range(a.epochs):
        if a.mine_every > 0 and ep % a.mine_every == 0 and a.tunnel_frac >= 0.0:
            hard = mine_hard_negatives(model, seqs, a.mine_stride)
            sampler.set_hard_negatives(hard)
            print("mined %d hard negatives (%d in tunnels)" % (len(hard), len(sampler.g_hard[1])), flush=True)
        model.train()
        tot = ce_sum = reg_sum = 0.0
        for _ in range(a.steps):
            xq, xc, lab, yaw = (torch.from_numpy(v) for v in sampler.batch(a.batch))
            logit, cs = model(xq, xc)
            l_ce = F.binary_cross_entropy_with_logits(logit[:, 0], lab)
            pos = lab > 0.5
            target = torch.stack([torch.cos(yaw), torch.sin(yaw)], dim=1)
            l_reg = ((cs - target) ** 2).sum(dim=1)[pos].mean()
            loss = (0.0 if a.no_ce else l_ce) + (0.0 if a.no_reg else a.reg_weight * l_reg)
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += loss.item(); ce_sum += l_ce.item(); reg_sum += l_reg.item()
        sched.step()
        model.eval()
        with torch.no_grad():
            xq, xc, lab, yaw = (torch.from_numpy(v) for v in val)
            logit, cs = model(xq, xc)
            acc = ((logit[:, 0] > 0).float() == lab).float().mean().item()
            pos = lab > 0.5
            err = np.abs(wrap(np.arctan2(cs[pos, 1].numpy(), cs[pos, 0].numpy()) - yaw[pos].numpy()))
        rec = dict(epoch=ep + 1, loss=tot / a.steps, l_ce=ce_sum / a.steps, l_reg=reg_sum / a.steps,
                   val_acc=acc, val_yaw_med_deg=float(np.degrees(np.median(err))),
                   time_s=time.time() - t0)
        log.append(rec)
        print("epoch %3d loss %.4f L_ce %.4f L_reg %.4f | val acc %.3f yaw med %.2f deg | %.0f s" % (
            rec["epoch"], rec["loss"], rec["l_ce"], rec["l_reg"], acc, rec["val_yaw_med_deg"], rec["time_s"]),
            flush=True)
        if a.save_every > 0 and (ep + 1) % a.save_every == 0 and ep + 1 < a.epochs:
            torch.save({"state": model.state_dict(), "meta": make_meta(a, rings, sectors, nparams, seqs, log)},
                       "%s.ep%02d.pt" % (a.out[:-3] if a.out.endswith(".pt") else a.out, ep + 1))
    torch.save({"state": model.state_dict(), "meta": make_meta(a, rings, sectors, nparams, seqs, log)}, a.out)
    print("saved %s" % a.out)


if __name__ == "__main__":
    main()
