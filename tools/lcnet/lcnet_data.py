"""LC-Net data: sequences written by lvi_lcnet_dataset (bev.f32, frames.csv, spec.txt)."""
import csv
import math
import os

import numpy as np


def read_spec(path):
    spec = {}
    with open(os.path.join(path, "spec.txt")) as f:
        for line in f:
            k, v = line.split(None, 1)
            spec[k] = v.strip()
    return spec


def yaw_of_quat(qw, qx, qy, qz):
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def quat_to_mat(qw, qx, qy, qz):
    return np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
        [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
        [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)]])


class Sequence:
    """One sequence: images (N, 2, R, S) float32, positions (N, 3), rotations (N, 3, 3), stamps."""

    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(path.rstrip("/"))
        spec = read_spec(path)
        self.rings, self.sectors = int(spec["rings"]), int(spec["sectors"])
        raw = np.fromfile(os.path.join(path, "bev.f32"), dtype="<f4")
        self.images = raw.reshape(-1, 2, self.rings, self.sectors)
        rows = list(csv.DictReader(open(os.path.join(path, "frames.csv"))))
        assert len(rows) == len(self.images), path
        self.stamps = np.array([float(r["stamp"]) for r in rows])
        self.pos = np.array([[float(r[k]) for k in "xyz"] for r in rows])
        self.rot = np.array([quat_to_mat(*(float(r[k]) for k in ("qw", "qx", "qy", "qz"))) for r in rows])

    def __len__(self):
        return len(self.images)

    def rel_yaw(self, q, m):
        """Yaw of R_match_query = R_wm^T R_wq: the rotation taking query to match coordinates."""
        r = self.rot[m].T @ self.rot[q]
        return math.atan2(r[1, 0], r[0, 0])


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


class PairSampler:
    """Deterministic pair sampler (numpy RandomState): positives closer than pos_dist [m],
    negatives farther than neg_dist [m]; half the positives are revisits (time gap > gap_s) where
    the sequence has them. Each scan is rolled by a random number of sectors (yaw augmentation)."""

    def __init__(self, seqs, rng, pos_dist=4.0, neg_dist=10.0, gap_s=20.0):
        self.seqs, self.rng = seqs, rng
        self.pos, self.rev, self.neg_near = [], [], []
        for si, s in enumerate(seqs):
            d = np.linalg.norm(s.pos[:, None, :2] - s.pos[None, :, :2], axis=2)
            dt = np.abs(s.stamps[:, None] - s.stamps[None, :])
            iu = np.triu_indices(len(s), 1)
            dd, tt = d[iu], dt[iu]
            for i, j in zip(iu[0][dd < pos_dist], iu[1][dd < pos_dist]):
                self.pos.append((si, i, j))
            for i, j in zip(iu[0][(dd < pos_dist) & (tt > gap_s)], iu[1][(dd < pos_dist) & (tt > gap_s)]):
                self.rev.append((si, i, j))
            m = (dd > neg_dist) & (dd < 3 * neg_dist)
            for i, j in zip(iu[0][m], iu[1][m]):
                self.neg_near.append((si, i, j))
        self.dists = {}

    def summary(self):
        return "positives %d (revisits %d), near negatives %d" % (len(self.pos), len(self.rev), len(self.neg_near))

    def _neg_far(self, neg_dist=10.0):
        while True:
            si = self.rng.randint(len(self.seqs))
            s = self.seqs[si]
            i, j = self.rng.randint(len(s)), self.rng.randint(len(s))
            if np.linalg.norm(s.pos[i, :2] - s.pos[j, :2]) > neg_dist:
                return si, i, j

    def _assemble(self, pairs, labels):
        """The batch of (seq, i, j) pairs: random order within the pair, random azimuth roll of
        each BEV image, the relative yaw corrected for the rolls."""
        xq, xc, yaw = [], [], []
        for si, i, j in pairs:
            s = self.seqs[si]
            if self.rng.rand() < 0.5:
                i, j = j, i
            kq, kc = self.rng.randint(s.sectors), self.rng.randint(s.sectors)
            xq.append(np.roll(s.images[i], kq, axis=2))
            xc.append(np.roll(s.images[j], kc, axis=2))
            yaw.append(wrap(s.rel_yaw(i, j) + (kc - kq) * 2 * np.pi / s.sectors))
        return (np.stack(xq).astype(np.float32), np.stack(xc).astype(np.float32),
                np.array(labels, np.float32), np.array(yaw, np.float32))

    def batch(self, n):
        """n pairs: images q (n,2,R,S), c (n,2,R,S), labels (n,), yaw (n,) [rad]."""
        pairs, labels = [], []
        for k in range(n):
            u = self.rng.rand()
            if k % 2 == 0:
                src = self.rev if (self.rev and u < 0.5) else self.pos
                pairs.append(src[self.rng.randint(len(src))]); labels.append(1.0)
            else:
                if self.neg_near and u < 0.5:
                    pairs.append(self.neg_near[self.rng.randint(len(self.neg_near))])
                else:
                    pairs.append(self._neg_far())
                labels.append(0.0)
        return self._assemble(pairs, labels)


def is_tunnel(seq):
    return "tunnel" in seq.name


class BalancedPairSampler(PairSampler):
    """PairSampler with sequence-group balancing and mined hard negatives (issue #7).

    Sequences are split into two groups, tunnels (name contains "tunnel") and the rest; a pair is
    drawn from the tunnel group with probability `tunnel_frac`, else from the rest, whatever the
    groups' sizes (so a few long tunnel runs do not take the city data's steps, nor the other way
    round). A negative comes from the mined hard-negative pool of its group (set_hard_negatives)
    with probability `hard_frac` when the pool is not empty. Same labels, yaw and augmentation."""

    def __init__(self, seqs, rng, tunnel_frac=0.25, hard_frac=0.0, **kw):
        super().__init__(seqs, rng, **kw)
        self.tunnel_frac, self.hard_frac = tunnel_frac, hard_frac
        tun = set(i for i, s in enumerate(seqs) if is_tunnel(s))
        self.group_seqs = [[i for i in range(len(seqs)) if i not in tun], sorted(tun)]

        def split(lst):
            return [[p for p in lst if p[0] not in tun], [p for p in lst if p[0] in tun]]
        self.g_pos, self.g_rev, self.g_neg_near = split(self.pos), split(self.rev), split(self.neg_near)
        self.g_hard = [[], []]

    def set_hard_negatives(self, pairs):
        tun = set(self.group_seqs[1])
        self.g_hard = [[p for p in pairs if p[0] not in tun], [p for p in pairs if p[0] in tun]]

    def summary(self):
        return super().summary() + "; tunnel group: %d sequences, %d positives, %d revisits" % (
            len(self.group_seqs[1]), len(self.g_pos[1]), len(self.g_rev[1]))

    def _neg_far_in(self, group, neg_dist=10.0):
        ids = self.group_seqs[group]
        while True:
            si = ids[self.rng.randint(len(ids))]
            s = self.seqs[si]
            i, j = self.rng.randint(len(s)), self.rng.randint(len(s))
            if np.linalg.norm(s.pos[i, :2] - s.pos[j, :2]) > neg_dist:
                return si, i, j

    def batch(self, n):
        pairs, labels = [], []
        for k in range(n):
            g = 1 if (self.group_seqs[1] and self.group_seqs[0] and self.rng.rand() < self.tunnel_frac) else (
                1 if not self.group_seqs[0] else 0)
            u = self.rng.rand()
            if k % 2 == 0:
                src = self.g_rev[g] if (self.g_rev[g] and u < 0.5) else self.g_pos[g]
                pairs.append(src[self.rng.randint(len(src))]); labels.append(1.0)
            else:
                if self.g_hard[g] and self.rng.rand() < self.hard_frac:
                    pairs.append(self.g_hard[g][self.rng.randint(len(self.g_hard[g]))])
                elif self.g_neg_near[g] and u < 0.5:
                    pairs.append(self.g_neg_near[g][self.rng.randint(len(self.g_neg_near[g]))])
                else:
                    pairs.append(self._neg_far_in(g))
                labels.append(0.0)
        return self._assemble(pairs, labels)
