#!/usr/bin/env python3
"""The discrete CQL step of benchmarks/bench_cql.cpp in PyTorch: batch 128, Q-network
dim -> 256 -> 256 -> 27, Adam 3e-5, Huber TD, CQL(H) alpha 0.5, gradient clipping at 10,
Polyak 0.005; states gathered from a float16 table of 4096 rows and converted per batch.
Prints steps/s per input dimension at 1 torch thread, once on 1 OpenBLAS thread and once on
OPENBLAS_NUM_THREADS (cql_vs_pytorch.sh sets 2, the cores skyrelay's automatic set-up uses),
and the better of the two: PyTorch's best use of the same cores."""
import argparse
import ctypes
import os
import time

import torch
import torch.nn.functional as F


def q_net(dim):
    return torch.nn.Sequential(torch.nn.Linear(dim, 256), torch.nn.ReLU(), torch.nn.Linear(256, 256), torch.nn.ReLU(),
                               torch.nn.Linear(256, 27))


def run(dim, seconds):
    torch.manual_seed(1)
    table = torch.randn(4096, dim).half()
    online, target = q_net(dim), q_net(dim)
    target.load_state_dict(online.state_dict())
    for p in target.parameters():
        p.requires_grad_(False)
    opt = torch.optim.Adam(online.parameters(), lr=3e-5)
    B = 128

    def step():
        i = torch.randint(0, 4095, (B,))
        s, s2 = table[i].float(), table[i + 1].float()
        a = torch.randint(0, 27, (B,))
        r = torch.rand(B)
        m = torch.ones(B)
        q = online(s)
        q_data = q.gather(1, a.unsqueeze(1)).squeeze(1)
        with torch.no_grad():
            a2 = online(s2).argmax(1, keepdim=True)
            y = r + 0.99 * m * target(s2).gather(1, a2).squeeze(1)
        loss = F.huber_loss(q_data, y, delta=1.0) + 0.5 * (torch.logsumexp(q, 1) - q_data).mean()
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(online.parameters(), 10.0)
        opt.step()
        with torch.no_grad():
            for pt, p in zip(target.parameters(), online.parameters()):
                pt.mul_(1 - 0.005).add_(p, alpha=0.005)
        return loss.item()

    for _ in range(20):
        step()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        step()
        n += 1
    return n / (time.perf_counter() - t0)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seconds", type=float, default=5.0)
    args = p.parse_args()
    torch.set_num_threads(1)
    openblas = ctypes.CDLL("libopenblas.so.0")  # the instance torch's BLAS calls already use
    configured = int(os.environ.get("OPENBLAS_NUM_THREADS", "2"))
    for dim in (5136, 64):
        rates = {}
        for threads in sorted({1, configured}):
            openblas.openblas_set_num_threads(threads)
            rates[threads] = run(dim, args.seconds)
            print(f"pytorch {torch.__version__} cql step dim {dim} (BLAS threads {threads}): "
                  f"{rates[threads]:.1f} steps/s")
        best = max(rates, key=rates.get)
        print(f"pytorch best, dim {dim}: {rates[best]:.1f} steps/s (BLAS threads {best})")


if __name__ == "__main__":
    main()
