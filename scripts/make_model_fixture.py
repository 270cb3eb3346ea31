#!/usr/bin/python3
"""Writes tests/data/mlp_fixture.h5: a small NGDF-style decoder evaluated by PyTorch.

The C++ tests load the same parameters into models/mlp.h and compare outputs, the L1 loss, the
gradients of every parameter and of the input, and the parameters after two Adam steps, within
1e-5 relative. Run once with Debian's python3-torch and python3-h5py; the tests never need torch.

  /usr/bin/python3 scripts/make_model_fixture.py tests/data/mlp_fixture.h5
"""
import sys

import h5py
import numpy as np
import torch
import torch.nn.functional as F

IN, HIDDEN, LAYERS, OUT, BATCH = 9, 16, 3, 6, 5
NORM_LAYERS = [1, 2, 3]


def build():
    torch.manual_seed(0)
    layers = []
    for l in range(LAYERS + 1):
        lin = torch.nn.Linear(IN if l == 0 else HIDDEN, OUT if l == LAYERS else HIDDEN)
        if l in NORM_LAYERS:
            lin = torch.nn.utils.weight_norm(lin, dim=0)
            with torch.no_grad():  # gains away from the row norms, so the chain rule is exercised
                lin.weight_g.mul_(torch.linspace(0.5, 1.5, lin.weight_g.shape[0]).unsqueeze(1))
        layers.append(lin)
    return torch.nn.ModuleList(layers).double()


def forward(layers, x):
    for l, lin in enumerate(layers):
        x = lin(x)
        x = F.softplus(x) if l == LAYERS else F.relu(x)
    return x


def main(path):
    layers = build()
    names = {}
    for l, lin in enumerate(layers):
        for key, p in lin.named_parameters():
            names["lin%d.%s" % (l, key)] = p
    g = torch.Generator().manual_seed(1)
    x = torch.randn(BATCH, IN, generator=g, dtype=torch.float64, requires_grad=True)
    target = torch.rand(BATCH, OUT, generator=g, dtype=torch.float64) * 0.3
    out = forward(layers, x)
    loss = F.l1_loss(out, target)
    loss.backward()
    with h5py.File(path, "w") as f:
        f.attrs["input_dim"], f.attrs["hidden_width"], f.attrs["hidden_layers"], f.attrs["output_dim"] = IN, HIDDEN, LAYERS, OUT
        f["weight_norm_layers"] = np.array(NORM_LAYERS, dtype=np.int64)
        f.attrs["torch_version"] = str(torch.__version__)
        for name, p in names.items():
            f["params/" + name] = p.detach().numpy()
            f["grads/" + name] = p.grad.detach().numpy()
        f["input"] = x.detach().numpy()          # (batch, in), one sample per row
        f["target"] = target.numpy()
        f["output"] = out.detach().numpy()
        f["loss"] = loss.item()
        f["input_grad"] = x.grad.numpy()
        # Two Adam steps (lr 1e-2, default betas) from these parameters with the same batch.
        opt = torch.optim.Adam(layers.parameters(), lr=1e-2)
        for _ in range(2):
            opt.zero_grad()
            F.l1_loss(forward(layers, x.detach()), target).backward()
            opt.step()
        for name, p in names.items():
            f["adam2/" + name] = p.detach().numpy()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tests/data/mlp_fixture.h5")
