"""A probe (issue 50): can a numba kernel for head size 8 beat torch's
scaled_dot_product_attention on a CPU? It could not: 1.9-3.3x slower (docs/speed.md).

    .venv/bin/python experiments/attention_head8_probe.py [THREADS]
"""

import sys
import time

import numba
import numpy as np
import torch
import torch.nn.functional as F
from numba import njit, prange

numba.config.THREADING_LAYER = "workqueue"

C = np.array(
    [1.0, 1.0, 0.5, 1 / 6, 1 / 24, 1 / 120, 1 / 720, 1 / 5040, 1 / 40320, 1 / 362880, 1 / 3628800],
    np.float32,
)
F32 = np.float32


@njit(fastmath=True, cache=True, inline="always")
def _exp_neg(x):  # exp(x) for x <= 0, float-only (vectorisable): (Taylor(x/32))^32
    y = max(x, F32(-30.0)) * F32(0.03125)
    p = F32(1 / 3628800)
    p = p * y + F32(1 / 362880)
    p = p * y + F32(1 / 40320)
    p = p * y + F32(1 / 5040)
    p = p * y + F32(1 / 720)
    p = p * y + F32(1 / 120)
    p = p * y + F32(1 / 24)
    p = p * y + F32(1 / 6)
    p = p * y + F32(0.5)
    p = p * y + F32(1.0)
    p = p * y + F32(1.0)
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    return p


@njit(parallel=True, fastmath=True, cache=True)
def attn8(q, kT, vT, out, scale):
    BH, S, D = q.shape
    for bh in prange(BH):
        s = np.empty(S, np.float32)
        for i in range(S):
            q0 = q[bh, i, 0] * scale
            q1 = q[bh, i, 1] * scale
            q2 = q[bh, i, 2] * scale
            q3 = q[bh, i, 3] * scale
            q4 = q[bh, i, 4] * scale
            q5 = q[bh, i, 5] * scale
            q6 = q[bh, i, 6] * scale
            q7 = q[bh, i, 7] * scale
            m = np.float32(-1e30)
            for j in range(S):
                x = (
                    q0 * kT[bh, 0, j]
                    + q1 * kT[bh, 1, j]
                    + q2 * kT[bh, 2, j]
                    + q3 * kT[bh, 3, j]
                    + q4 * kT[bh, 4, j]
                    + q5 * kT[bh, 5, j]
                    + q6 * kT[bh, 6, j]
                    + q7 * kT[bh, 7, j]
                )
                s[j] = x
                m = max(m, x)
            tot = np.float32(0)
            a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = np.float32(0)
            for j in range(S):
                e = _exp_neg(s[j] - m)
                tot += e
                a0 += e * vT[bh, 0, j]
                a1 += e * vT[bh, 1, j]
                a2 += e * vT[bh, 2, j]
                a3 += e * vT[bh, 3, j]
                a4 += e * vT[bh, 4, j]
                a5 += e * vT[bh, 5, j]
                a6 += e * vT[bh, 6, j]
                a7 += e * vT[bh, 7, j]
            r = F32(1.0) / tot
            out[bh, i, 0] = a0 * r
            out[bh, i, 1] = a1 * r
            out[bh, i, 2] = a2 * r
            out[bh, i, 3] = a3 * r
            out[bh, i, 4] = a4 * r
            out[bh, i, 5] = a5 * r
            out[bh, i, 6] = a6 * r
            out[bh, i, 7] = a7 * r


def ours(q, k, v):
    b, h, s, d = q.shape
    qn = q.reshape(b * h, s, d).contiguous().numpy()
    kT = k.reshape(b * h, s, d).transpose(1, 2).contiguous().numpy()
    vT = v.reshape(b * h, s, d).transpose(1, 2).contiguous().numpy()
    out = np.empty_like(qn)
    attn8(qn, kT, vT, out, np.float32(d**-0.5))
    return torch.from_numpy(out).view(b, h, s, d)


def t(fn, n=3):
    fn()
    best = 1e9
    for _ in range(n):
        a = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - a)
    return best


def main() -> None:
    threads = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    torch.set_num_threads(threads)
    numba.set_num_threads(threads)
    for m, b in ((15, 64), (30, 16), (50, 4)):
        s = m * m
        g = torch.Generator().manual_seed(0)
        q, k, v = (torch.randn(b, 8, s, 8, generator=g) * 2 for _ in range(3))
        ref = F.scaled_dot_product_attention(q, k, v)
        got = ours(q, k, v)
        ts = t(lambda q=q, k=k, v=v: F.scaled_dot_product_attention(q, k, v))
        to = t(lambda q=q, k=k, v=v: ours(q, k, v))
        print(
            f"M={m} threads={threads}: sdpa {ts / b * 1000:.3f} ms/map, ours "
            f"{to / b * 1000:.3f} ms/map ({ts / to:.2f}x), max |diff| "
            f"{float((got - ref).abs().max()):.2e}",
            flush=True,
        )


if __name__ == "__main__":
    main()
