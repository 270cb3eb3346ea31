#!/usr/bin/python3
"""Writes tests/data/vn_fixture.h5: ngdf's shape encoder and occupancy decoder evaluated by a PyTorch
port of NDF's network (ndf_robot's VNN_ResnetPointnet and DecoderInner, read from
src/ndf_robot/model/{vnn_occupancy_net_pointnet_dgcnn,layers_equi}.py and written again here).

Input: an ngdf.encoder file (tests/field_probe write-encoder, random initialisation). Its weights
are redrawn here (every tensor, NDF's zero-initialised fc_1 included, so every path is exercised),
written back, and the file gains golden/{cloud,points,latent,logits}: a 96-point cloud, 40 query
points, the port's latent and occupancy logits in float64. tests/models/vn_test.cc loads the file
with ReadEncoderFile and compares the C++ forward passes with these values.

ngdf's layout against NDF's: the same tensor names (NDF's state dict) and VN layers; conv_pos maps 3
edge features to `hidden` channels (NDF: 128, which is its hidden); the decoder's first layer is
fc_p over the features (z.p, |p|^2, z.(W z)) where NDF's fc_in reads (|p|^2, z.p, z.(W z)): its
columns are permuted below when loading into the port. Run once with Debian's python3-torch and
python3-h5py; the tests never need torch:

  build/tests/field_probe write-encoder tests/data/vn_fixture.h5
  /usr/bin/python3 scripts/make_vn_fixture.py tests/data/vn_fixture.h5
"""
import sys

import h5py
import numpy as np
import torch

EPS = 1e-6  # layers_equi.EPS


def knn(x, k):  # layers_equi.knn: x (B, D, N) -> (B, N, k), the point itself included
    inner = -2 * torch.matmul(x.transpose(2, 1), x)
    xx = torch.sum(x ** 2, dim=1, keepdim=True)
    return (-xx - inner - xx.transpose(2, 1)).topk(k=k, dim=-1)[1]


def graph_feature_cross(x, k):  # layers_equi.get_graph_feature_cross, on the CPU
    batch, _, _, n = x.size()
    x = x.view(batch, -1, n)
    idx = (knn(x, k) + torch.arange(batch).view(-1, 1, 1) * n).view(-1)
    dims = x.size(1) // 3
    x = x.transpose(2, 1).contiguous()
    feature = x.view(batch * n, -1)[idx, :].view(batch, n, k, dims, 3)
    x = x.view(batch, n, 1, dims, 3).repeat(1, 1, k, 1, 1)
    cross = torch.cross(feature, x, dim=-1)
    return torch.cat((feature - x, x, cross), dim=3).permute(0, 3, 4, 1, 2).contiguous()


def vn_linear(w, x):  # VNLinear: x (B, C_in, 3, ...)
    return torch.nn.functional.linear(x.transpose(1, -1), w).transpose(1, -1)


def vn_leaky(p, d, slope):  # the nonlinearity of VNLeakyReLU and VNLinearLeakyReLU
    dot = (p * d).sum(2, keepdim=True)
    mask = (dot >= 0).to(p.dtype)
    d_norm_sq = (d * d).sum(2, keepdim=True)
    return slope * p + (1 - slope) * (mask * p + (1 - mask) * (p - (dot / (d_norm_sq + EPS)) * d))


def encoder_forward(t, cfg, points):  # VNN_ResnetPointnet.forward (meanpool)
    p = (points * cfg["input_scale"]).unsqueeze(0).unsqueeze(1).transpose(2, 3)
    feat = graph_feature_cross(p, cfg["neighbours"])
    net = vn_leaky(vn_linear(t["conv_pos.map_to_feat.weight"], feat), vn_linear(t["conv_pos.map_to_dir.weight"], feat),
                   cfg["conv_pos_slope"]).mean(dim=-1)
    net = vn_linear(t["fc_pos.map_to_feat.weight"], net)
    for b in range(cfg["blocks"]):
        pre = "block_%d." % b
        a0 = vn_leaky(net, vn_linear(t[pre + "actvn_0.map_to_dir.weight"], net), cfg["slope"])
        h = vn_linear(t[pre + "fc_0.map_to_feat.weight"], a0)
        a1 = vn_leaky(h, vn_linear(t[pre + "actvn_1.map_to_dir.weight"], h), cfg["slope"])
        net = vn_linear(t[pre + "shortcut.map_to_feat.weight"], net) + vn_linear(t[pre + "fc_1.map_to_feat.weight"], a1)
        if b + 1 < cfg["blocks"]:
            net = torch.cat([net, net.mean(dim=-1, keepdim=True).expand(net.size())], dim=1)
    net = net.mean(dim=-1)
    net = vn_leaky(net, vn_linear(t["actvn_c.map_to_dir.weight"], net), cfg["slope"])
    return vn_linear(t["fc_c.map_to_feat.weight"], net)[0]  # (C, 3)


def decoder_forward(t, cfg, z, points):  # DecoderInner.forward (z_dim = C, c_dim = 0, leaky)
    F = torch.nn.functional
    p = (points * cfg["input_scale"]).unsqueeze(0)
    z = z.unsqueeze(0)
    c = z.size(1)
    net = (p * p).sum(2, keepdim=True)
    net_z = torch.einsum("bmi,bni->bmn", p, z)
    z_dir = vn_linear(t["z_in.map_to_feat.weight"], z)
    z_inv = (z * z_dir).sum(-1).unsqueeze(1).repeat(1, p.size(1), 1)
    net = torch.cat([net, net_z, z_inv], dim=2)
    # ngdf's fc_p reads (z.p, |p|^2, z.(W z)); NDF's fc_in (|p|^2, z.p, z.(W z)).
    w = t["fc_p.weight"]
    fc_in = torch.cat([w[:, c:c + 1], w[:, :c], w[:, c + 1:]], dim=1)
    net = F.linear(net, fc_in, t["fc_p.bias"])
    for b in range(cfg["decoder_blocks"]):  # ResnetBlockFC: size_in == size_out, no shortcut
        pre = "block%d." % b
        h = F.linear(F.relu(net), t[pre + "fc_0.weight"], t[pre + "fc_0.bias"])
        net = net + F.linear(F.relu(h), t[pre + "fc_1.weight"], t[pre + "fc_1.bias"])
    return F.linear(F.leaky_relu(net, 0.2), t["fc_out.weight"], t["fc_out.bias"])[0, :, 0]


def main(path):
    rng = np.random.default_rng(3)
    with h5py.File(path, "r+") as f:
        e, d = f["config/encoder"], f["config/decoder"]
        cfg = {k: e[k][()] for k in ("neighbours", "input_scale", "hidden", "latent_channels", "blocks",
                                     "conv_pos_slope", "slope")}
        cfg["decoder_blocks"] = int(d["blocks"][()])
        cfg = {k: (float(v) if isinstance(v, (float, np.floating)) else int(v)) for k, v in cfg.items()}
        tensors = {}
        for group in ("encoder", "decoder"):
            for name, dataset in f[group].items():
                fan_in = dataset.shape[-1] if len(dataset.shape) == 2 else 8
                values = rng.uniform(-1, 1, dataset.shape) / np.sqrt(fan_in)
                dataset[...] = values.astype(np.float32)
                tensors[name] = torch.tensor(dataset[...], dtype=torch.float64)
        i = np.arange(96)
        cloud = np.stack([0.05 * np.cos(i), 0.04 * np.sin(1.3 * i), 0.07 * np.cos(0.7 * i) + 0.01 * np.sin(2.1 * i)], 1)
        cloud = (cloud - cloud.mean(0)).astype(np.float32)
        points = rng.uniform(-0.08, 0.08, (40, 3)).astype(np.float32)
        with torch.no_grad():
            z = encoder_forward(tensors, cfg, torch.tensor(cloud, dtype=torch.float64))
            logits = decoder_forward(tensors, cfg, z, torch.tensor(points, dtype=torch.float64))
        for name in ("golden/cloud", "golden/points", "golden/latent", "golden/logits"):
            if name in f:
                del f[name]
        f["golden/cloud"] = cloud
        f["golden/points"] = points
        f["golden/latent"] = z.numpy().reshape(-1)
        f["golden/logits"] = logits.numpy()
        f["golden"].attrs["torch_version"] = str(torch.__version__)
        f["golden"].attrs["source"] = "scripts/make_vn_fixture.py: a port of ndf_robot's VNN_ResnetPointnet and DecoderInner"


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tests/data/vn_fixture.h5")
