"""LC-Net: a siamese encoder over polar BEV scans with an overlap head and a yaw head.

Encoder (one scan → descriptors), exported as lcnet_encoder.onnx:
  input  bev    (B, 2, R, S)  polar BEV (lvi/loop/polar_bev.hpp): R range rings × S azimuth sectors
  output local  (B, C, S/2)   yaw-equivariant column features (a yaw of k·2Δ shifts them by k)
  output global (B, G)        yaw-invariant descriptor for retrieval (pooled over azimuth)
Head (two descriptors → outputs), exported as lcnet_head.onnx. Inputs are L2-normalised outside
the graph (per column for `local`, whole vector for `global`), in C++ as in Python:
  inputs fq, fc (B, C, W), gq, gc (B, G)
  output overlap (B, 1)  logit of "the two scans overlap" (trained by L_ce)
  output yaw_cs  (B, 2)  (cos, sin) of the yaw taking query to candidate coordinates (L_reg);
                         the angle is atan2(sin, cos), taken in C++ (atan2 does not export).
The head correlates the column features at every circular shift (a fixed linear map of the
W × W similarity matrix), so the yaw head reads a soft arg-max of that correlation.
Only ops that OpenCV 4.6's ONNX importer handles (see ../shared/TOOLCHAIN.md): fixed pooling
sizes, no atan2, no adaptive pooling, encoder and head in separate graphs.
"""
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F


class CircConv(nn.Module):
    """3×3 conv, circular padding along azimuth (width), zero padding along range (height)."""

    def __init__(self, cin, cout):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, 3, padding=(1, 0), bias=False)
        self.bn = nn.BatchNorm2d(cout)

    def forward(self, x):
        x = torch.cat([x[:, :, :, -1:], x, x[:, :, :, :1]], dim=3)
        return F.relu(self.bn(self.conv(x)))


class Encoder(nn.Module):
    def __init__(self, rings=20, sectors=120, local_dim=16, global_dim=32):
        super().__init__()
        assert rings % 4 == 0 and sectors % 2 == 0
        self.c1 = CircConv(2, 16)
        self.p1 = nn.MaxPool2d((2, 2))
        self.c2 = CircConv(16, 32)
        self.p2 = nn.MaxPool2d((2, 1))
        self.c3 = CircConv(32, 32)
        self.p3 = nn.MaxPool2d((rings // 4, 1))  # fixed size: collapses range
        self.local = nn.Conv2d(32, local_dim, 1)
        w = sectors // 2
        self.avg = nn.AvgPool2d((1, w))
        self.max = nn.MaxPool2d((1, w))
        self.fc = nn.Linear(64, global_dim)
        self.width = w

    def forward(self, x):
        x = self.p1(self.c1(x))
        x = self.p2(self.c2(x))
        x = self.p3(self.c3(x))                        # (B, 32, 1, W)
        loc = self.local(x).reshape(x.shape[0], -1, self.width)
        pooled = torch.cat([self.avg(x), self.max(x)], dim=1).reshape(x.shape[0], 64)
        return loc, self.fc(pooled)


def circulant_map(w):
    """(W·W, W) matrix: corr[s] = mean_i M[i, (i + s) mod W] for M flattened row-major."""
    m = np.zeros((w * w, w), np.float32)
    for i in range(w):
        for j in range(w):
            m[i * w + j, (j - i) % w] = 1.0 / w
    return torch.from_numpy(m)


class Head(nn.Module):
    def __init__(self, width=60):
        super().__init__()
        self.width = width
        self.register_buffer("circ", circulant_map(width))
        self.tau = nn.Parameter(torch.tensor(10.0))  # softmax temperature (a Mul: Exp of an initializer does not load in OpenCV)
        self.overlap = nn.Sequential(nn.Linear(3, 16), nn.ReLU(), nn.Linear(16, 1))
        self.yaw = nn.Linear(width, 2)

    def forward(self, fq, fc, gq, gc):
        w = self.width
        m = torch.matmul(fq.transpose(1, 2), fc)       # (B, W, W): column cosines
        corr = torch.matmul(m.reshape(-1, w * w), self.circ)  # (B, W): mean cosine per shift
        mx = torch.max(corr, dim=1, keepdim=True)[0]
        mn = torch.mean(corr, dim=1, keepdim=True)
        cg = torch.sum(gq * gc, dim=1, keepdim=True)   # global cosine
        logit = self.overlap(torch.cat([cg, mx, mn], dim=1))
        p = torch.softmax(corr * self.tau, dim=1)
        return logit, self.yaw(p)


def normalize_local(f):
    return f / (f.norm(dim=1, keepdim=True) + 1e-6)


def normalize_global(g):
    return g / (g.norm(dim=1, keepdim=True) + 1e-6)


class LcNet(nn.Module):
    def __init__(self, rings=20, sectors=120, local_dim=16, global_dim=32):
        super().__init__()
        self.encoder = Encoder(rings, sectors, local_dim, global_dim)
        self.head = Head(sectors // 2)

    def describe(self, x):
        loc, glo = self.encoder(x)
        return normalize_local(loc), normalize_global(glo)

    def forward(self, xq, xc):
        fq, gq = self.describe(xq)
        fc, gc = self.describe(xc)
        return self.head(fq, fc, gq, gc)
