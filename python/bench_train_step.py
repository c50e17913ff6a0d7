#!/usr/bin/python3
"""One training step of the radarplace network in PyTorch, for comparison with C++.

    /usr/bin/python3 python/bench_train_step.py --threads N --steps S [--backbone lite
        --width 128 --dim 256 --batch 12]

Same model (python/radarplace_nets.py), same loss (Ye et al., as lib/train/instance_loss
computes it), Adam, random images in [0, 1]. Prints `images_per_s <value>`.
"""
import argparse
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import radarplace_nets  # noqa: E402


def instance_loss(f, tau=0.1):
    n = f.shape[0]
    m = n // 2
    f = torch.nn.functional.normalize(f, dim=1)
    logits = f @ f.detach().t() / tau
    eye = torch.eye(n, dtype=torch.bool)
    log_p = torch.log_softmax(logits.masked_fill(eye, float("-inf")), 1)
    pair = (torch.arange(n) + m) % n
    log_pos = log_p.gather(1, pair[:, None]).squeeze(1)
    neg = ~eye
    neg[torch.arange(n), pair] = False
    log_not = torch.log1p(-log_p.exp().clamp_max(1 - 1e-6)).masked_fill(~neg, 0.0)
    return -(log_pos + log_not.sum(1)).sum() / n


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--steps", type=int, default=10)
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--backbone", default="lite")
    p.add_argument("--width", type=int, default=128)
    p.add_argument("--dim", type=int, default=256)
    p.add_argument("--batch", type=int, default=12)
    p.add_argument("--dropout", type=float, default=0.1)  # the lite preset's
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(1)
    net = radarplace_nets.EmbeddingNet(a.backbone, a.dim, a.dropout)
    net.train()
    opt = torch.optim.Adam(net.parameters(), lr=3e-4)
    x = torch.rand(2 * a.batch, 1, a.width, a.width)

    def step():
        loss = instance_loss(net.head(net.trunk(x), True))
        opt.zero_grad()
        loss.backward()
        opt.step()

    for _ in range(a.warmup):
        step()
    times = []
    for _ in range(a.steps):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    times.sort()
    median = times[len(times) // 2]
    print(f"images_per_s {2 * a.batch / median:.3f}")
    print(f"step_s {median:.4f}")


if __name__ == "__main__":
    main()
