"""Export a trained LC-Net checkpoint as two ONNX files (encoder, head; opset 11) plus
lcnet_spec.json (input spec, output shapes, training metadata) and a reference sample
(reference/: inputs and PyTorch's outputs as raw float32) that the C++ tests compare against."""
import argparse
import json
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lcnet_data import Sequence, read_spec  # noqa: E402
from lcnet_model import LcNet, normalize_global, normalize_local  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--out", required=True, help="models folder")
    ap.add_argument("--sample", required=True, help="sequence folder giving the reference scans")
    ap.add_argument("--sample-frames", type=int, nargs=2, default=[0, 40])
    ap.add_argument("--extra-meta", default="", help="JSON file merged into the spec's training block")
    a = ap.parse_args()
    torch.set_num_threads(1)
    ck = torch.load(a.checkpoint)
    meta = ck["meta"]
    model = LcNet(meta["rings"], meta["sectors"])
    model.load_state_dict(ck["state"])
    model.eval()
    enc, head = model.encoder, model.head
    os.makedirs(os.path.join(a.out, "reference"), exist_ok=True)
    r, s = meta["rings"], meta["sectors"]
    x = torch.zeros(1, 2, r, s)
    torch.onnx.export(enc, (x,), os.path.join(a.out, "lcnet_encoder.onnx"), opset_version=11,
                      input_names=["bev"], output_names=["local", "global"], do_constant_folding=True)
    with torch.no_grad():
        fl, gl = enc(x)
    fq, gq = normalize_local(fl), normalize_global(gl)
    torch.onnx.export(head, (fq, fq, gq, gq), os.path.join(a.out, "lcnet_head.onnx"), opset_version=11,
                      input_names=["fq", "fc", "gq", "gc"], output_names=["overlap", "yaw_cs"],
                      do_constant_folding=True)
    # Reference: two scans of the sample sequence, the second also rolled by 17 sectors.
    seq = Sequence(a.sample)
    i, j = a.sample_frames
    xs = torch.from_numpy(np.stack([seq.images[i], seq.images[j]]).astype(np.float32))
    with torch.no_grad():
        fl, gl = enc(xs)
        f, g = normalize_local(fl), normalize_global(gl)
        logit, cs = head(f[:1], f[1:], g[:1], g[1:])
    ref = os.path.join(a.out, "reference")
    xs.numpy().astype("<f4").tofile(os.path.join(ref, "bev_pair.f32"))
    fl.numpy().astype("<f4").tofile(os.path.join(ref, "local_pair.f32"))
    gl.numpy().astype("<f4").tofile(os.path.join(ref, "global_pair.f32"))
    np.concatenate([logit.numpy().ravel(), cs.numpy().ravel()]).astype("<f4").tofile(
        os.path.join(ref, "head_out.f32"))
    proj = read_spec(a.sample)
    spec = dict(
        format="lcnet-onnx-v1",
        encoder="lcnet_encoder.onnx", head="lcnet_head.onnx", opset=11,
        input=dict(name="bev", shape=[1, 2, r, s], layout="NCHW [channel][ring][sector]",
                   projection={k: float(proj[k]) for k in
                               ("rings", "sectors", "min_range", "max_range", "z_min", "z_max",
                                "density_saturation")}),
        encoder_outputs=dict(local=list(fl.shape[1:]), global_=list(gl.shape[1:])),
        head_inputs="fq, fc: local L2-normalised per column; gq, gc: global L2-normalised",
        head_outputs=dict(overlap="logit (sigmoid → probability)",
                          yaw_cs="(cos, sin) of the yaw taking query to candidate coordinates"),
        reference=dict(sample=seq.name, frames=[i, j], files=sorted(os.listdir(ref))),
        training={k: v for k, v in meta.items() if k != "log"},
        training_log_tail=meta["log"][-3:],
    )
    if a.extra_meta:
        spec["training"].update(json.load(open(a.extra_meta)))
    with open(os.path.join(a.out, "lcnet_spec.json"), "w") as f:
        json.dump(spec, f, indent=1)
    print("exported to %s: local %s global %s; reference logit %.6f cs %s" % (
        a.out, tuple(fl.shape[1:]), tuple(gl.shape[1:]), logit.item(), cs.numpy().ravel()))


if __name__ == "__main__":
    main()
