"""SPT's fast paths on the CPU: self-attention kernels for head size 8 (numba, forward and
backward), and oneDNN's linear layers.

SPT attends over all M^2 cells with 8 heads of size 8. PyTorch's CPU attention
(``scaled_dot_product_attention``) tiles its work for large heads: with 8 channels a score
it spends about 3.5 ns on each query-key pair (AMD EPYC, one thread), most of it outside the
arithmetic. The kernels here take one query row at a time against all keys, with keys and
values stored channel-major so that every inner loop runs along the keys and vectorises:

- forward: scores, their maximum, ``exp`` (a vectorisable polynomial, relative error under
  2e-7), their sum, and the weighted values, all on one row held in the L1 cache; the
  log-sum-exp of each row is kept for the backward pass;
- backward (two passes, no two threads ever write the same place): along query rows for
  dQ, along key columns for dK and dV, each recomputing the probabilities from the
  log-sum-exp.

The attention kernels read Q, K and V straight from the ``(B, S, 3d)`` output of the layer's
input projection and write ``(B, S, d)``, so the head permutes of the SDPA path disappear
too. Threads: ``torch.get_num_threads()``, on numba's own pool (its ``workqueue`` layer, see
``planners.exact``). The linear layers go to oneDNN (``torch.ops.mkldnn._linear_pointwise``,
the feed-forward ReLU fused in), which for these shapes (d = 64 in or out) is 2-3x faster
than ``nn.Linear``'s forward pass, and 2x for the input gradient.
Whether each pays is measured, not assumed: the first time a process needs them,
``measured_choice`` times each fast path against PyTorch's on a small problem (SPT's shapes,
a second or two, numba's compilation aside), for inference and training apart, and keeps only
what was faster.
``cpu_kernels(False)`` turns all of it off, for comparison; so does ``SPT_CPU_KERNELS=0``.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import time
import weakref
from collections.abc import Callable, Iterator

import numba
import numpy as np
import torch
from numba import prange

if "NUMBA_THREADING_LAYER" not in os.environ:  # as planners.exact: never load libgomp
    numba.config.THREADING_LAYER = "workqueue"

#: The head size the kernels are written for (the paper's SPT: d = 64, 8 heads).
HEAD = 8
#: Set to 0 to keep PyTorch's ops for SPT whatever the measurement says.
ENV = "SPT_CPU_KERNELS"
_enabled = [os.environ.get(ENV, "1") != "0"]


@contextlib.contextmanager
def cpu_kernels(enabled: bool) -> Iterator[None]:
    """Within the block, SPT uses its CPU fast paths (these kernels, oneDNN's linear layers)
    where they apply and pay, or never (``False``: PyTorch's ops, ``sdpa_attention`` and
    ``nn.Linear``, as ``planners.benchmark`` times them beside the fast paths)."""
    old = _enabled[0]
    _enabled[0] = bool(enabled)
    try:
        yield
    finally:
        _enabled[0] = old


def use_kernels(x: torch.Tensor, heads: int, dropout: float) -> bool:
    """Whether a transformer layer on ``x`` (B, S, d) takes the fast paths: they are on
    (``cpu_kernels``), and it is float32 on the CPU, head size 8, no dropout and no autocast
    to a lower precision (bf16 keeps PyTorch's path)."""
    return (_enabled[0] and x.device.type == "cpu" and x.dtype == torch.float32
            and x.shape[-1] == heads * HEAD and dropout == 0.0
            and not torch.is_autocast_enabled("cpu") and _pays("attention"))


def sdpa_attention(qkv: torch.Tensor, heads: int, dropout: float = 0.0) -> torch.Tensor:
    """PyTorch's path, the reference: ``qkv`` (B, S, 3d) split into heads, then
    ``scaled_dot_product_attention``, (B, S, d)."""
    b, s, three_d = qkv.shape
    d = three_d // 3
    q, k, v = qkv.view(b, s, 3, heads, d // heads).permute(2, 0, 3, 1, 4)
    a = torch.nn.functional.scaled_dot_product_attention(q, k, v, dropout_p=dropout)
    return a.transpose(1, 2).reshape(b, s, d)


def best_ms(fns: dict[str, Callable[[], object]], rounds: int = 3) -> dict[str, float]:
    """Fastest of ``rounds`` timed calls of each function, called in turn after a warm-up."""
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(rounds):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], 1000 * (time.perf_counter() - t0))
    return best


@functools.cache
def measured_choice(measure: Callable[[dict], dict[str, float]] = best_ms) -> dict:
    """Which fast paths pay on this CPU, measured once a process on SPT's shapes (about a
    second), for inference (forward) and for training (forward and backward) apart: the
    attention kernels against ``scaled_dot_product_attention`` at M = 30 (d = 64, 8 heads),
    oneDNN's linear layer against ``nn.Linear`` (d -> 8d, 16 maps at M = 15).
    ``measure`` maps named functions to their ms. Returns {"attention": {"infer": bool,
    "train": bool}, "linear": {...}, "ms": {...}}."""
    with torch.inference_mode(False), torch.enable_grad():  # whatever mode the caller is in
        ms = _measure_paths(measure)
    inf = float("inf")
    return {"attention": {k: ms[f"attention_kernels_{k}"] < ms[f"attention_sdpa_{k}"]
                          for k in ("infer", "train")},
            "linear": {k: ms.get(f"linear_onednn_{k}", inf) < ms[f"linear_nn_{k}"]
                       for k in ("infer", "train")},
            "ms": ms}


def _measure_paths(measure: Callable[[dict], dict[str, float]]) -> dict[str, float]:
    gen = torch.Generator().manual_seed(0)
    # attention at M = 30 (900 cells; 2 maps, 1 for training): at M = 15 the two were
    # within the noise of a busy machine on two threads, and the choice flipped between runs
    qkv = torch.randn(2, 900, 3 * 64, generator=gen).requires_grad_()
    qkv1 = qkv.detach()[:1].clone().requires_grad_()
    g = torch.randn(1, 900, 64, generator=gen)
    x = torch.randn(16 * 225, 64, generator=gen).requires_grad_()
    layer = torch.nn.Linear(64, 512)
    gl = torch.randn(16 * 225, 512, generator=gen)

    def onednn(grad: bool) -> torch.Tensor:
        if grad:
            return _Linear.apply(x, layer.weight, layer.bias, False)
        return _pointwise(x, layer.weight, layer.bias, "none", [], "")

    fns = {"attention_kernels_infer": lambda: attention_h8(qkv.detach(), 8),
           "attention_sdpa_infer": lambda: torch.no_grad()(sdpa_attention)(qkv, 8),
           "attention_kernels_train": lambda: attention_h8(qkv1, 8).backward(g),
           "attention_sdpa_train": lambda: sdpa_attention(qkv1, 8).backward(g),
           "linear_nn_infer": lambda: torch.no_grad()(layer)(x),
           "linear_nn_train": lambda: layer(x).backward(gl)}
    if _pointwise is not None:
        fns["linear_onednn_infer"] = lambda: onednn(False)
        fns["linear_onednn_train"] = lambda: onednn(True).backward(gl)
    return measure(fns)


def _pays(path: str) -> bool:
    return measured_choice()[path]["infer" if not torch.is_grad_enabled() else "train"]


try:
    _pointwise = torch.ops.mkldnn._linear_pointwise
    _reorder = torch.ops.mkldnn._reorder_linear_weight
except (AttributeError, RuntimeError):  # a build without oneDNN
    _pointwise = _reorder = None

#: oneDNN's own layout of each layer's weight for inference, with the weight's version
#: counter when it was made (an optimiser step changes the version: the copy is made again)
_packed: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def packed_weight(layer: torch.nn.Linear, rows: int) -> torch.Tensor:
    """``layer.weight`` in oneDNN's blocked layout (1.2-1.3x faster products here), made
    once per weight version; ``rows``, the batch it is first made for, is a hint only."""
    version = layer.weight._version
    hit = _packed.get(layer)
    if hit is None or hit[0] != version:
        hit = (version, _reorder(layer.weight.detach(), rows))
        _packed[layer] = hit
    return hit[1]


class _Linear(torch.autograd.Function):
    """y = x W^T + b (then ReLU) by oneDNN; backward: dx by oneDNN too, dW by ``torch.mm``
    (measured the faster of the two for that product)."""

    @staticmethod
    def forward(ctx, x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor,
                relu: bool) -> torch.Tensor:
        y = _pointwise(x, weight, bias, "relu" if relu else "none", [], "")
        ctx.relu = relu
        ctx.save_for_backward(x, weight, y if relu else None)
        return y

    @staticmethod
    def backward(ctx, g: torch.Tensor):
        x, weight, y = ctx.saved_tensors
        if ctx.relu:
            g = torch.ops.aten.threshold_backward(g, y, 0.0)  # ReLU: zero where y <= 0
        g2 = g.reshape(-1, g.shape[-1])
        dx = _pointwise(g2, weight.t().contiguous(), None, "none", [], "").view(x.shape)
        dw = torch.mm(g2.t(), x.reshape(-1, x.shape[-1]))
        return dx, dw, g2.sum(0), None


def linear(x: torch.Tensor, layer: torch.nn.Linear, relu: bool = False) -> torch.Tensor:
    """``layer(x)`` (then ReLU) by oneDNN, where the build has it (differentiable), else by
    the layer itself."""
    if _pointwise is None or not _pays("linear"):
        y = layer(x)
        return torch.relu(y) if relu else y
    if not torch.is_grad_enabled():
        w = packed_weight(layer, x.numel() // x.shape[-1])
        return _pointwise(x, w, layer.bias, "relu" if relu else "none", [], "")
    return _Linear.apply(x, layer.weight, layer.bias, relu)


@numba.njit(fastmath=True, cache=True, inline="always")
def _exp_poly(x):
    """exp(x) for x <= 0 as 2^n * e^g, |g| <= ln2 / 2 (Cody-Waite split of ln 2, degree-6
    Taylor): returns (e^g, n); the caller builds 2^n in float32 exponent bits (see
    ``_exp_row``) and multiplies."""
    n = np.floor(x * np.float32(1.4426950408889634) + np.float32(0.5))
    g = x - n * np.float32(0.693359375)
    g = g + n * np.float32(2.12194440e-4)
    p = np.float32(1.0 / 720.0)
    p = p * g + np.float32(1.0 / 120.0)
    p = p * g + np.float32(1.0 / 24.0)
    p = p * g + np.float32(1.0 / 6.0)
    p = p * g + np.float32(0.5)
    p = p * g + np.float32(1.0)
    p = p * g + np.float32(1.0)
    return p, n


@numba.njit(fastmath=True, cache=True)
def _exp_row(x, shift, out, bits, n_items):
    """out[j] = exp(x[j] - shift) for j < n_items (arguments below -87 count as -87, whose
    exp, 1.6e-38, is nothing beside a row's largest term, exp(0) = 1). ``bits`` is an int32
    scratch row: 2^n is built in its exponent field, then read as float32."""
    two_n = bits.view(np.float32)
    for j in range(n_items):
        p, n = _exp_poly(max(x[j] - shift, np.float32(-87.0)))
        out[j] = p
        bits[j] = (np.int32(n) + np.int32(127)) << np.int32(23)
    for j in range(n_items):
        out[j] *= two_n[j]


@numba.njit(fastmath=True, cache=True)
def _channel_major(qkv, b, col, dst):
    """dst[c, j] = qkv[b, j, col + c] for c < 8: one head's Q, K or V, channel-major."""
    s = qkv.shape[1]
    for j in range(s):
        for c in range(8):
            dst[c, j] = qkv[b, j, col + c]


@numba.njit(fastmath=True, cache=True)
def _row_max(x, n_items, scratch):
    """max(x[:n_items]) on the float32 bits read as int32 (order-preserving once the
    magnitude bits of negatives are flipped): an integer max, which vectorises; a float one
    does not here. ``scratch``: one int32, to read the result back as float32."""
    xi = x.view(np.int32)
    m = np.int32(-2147483647)
    for j in range(n_items):
        k = xi[j]
        m = max(m, k ^ ((k >> np.int32(31)) & np.int32(0x7FFFFFFF)))
    scratch[0] = m ^ ((m >> np.int32(31)) & np.int32(0x7FFFFFFF))
    return scratch.view(np.float32)[0]


@numba.njit(fastmath=True, cache=True)
def _scores4(kt, q, o0, o1, o2, o3):
    """o_r[j] = q[r] . k_j for four query rows r at once: each key load serves all four."""
    a0, a1, a2, a3 = q[0, 0], q[0, 1], q[0, 2], q[0, 3]
    a4, a5, a6, a7 = q[0, 4], q[0, 5], q[0, 6], q[0, 7]
    b0, b1, b2, b3 = q[1, 0], q[1, 1], q[1, 2], q[1, 3]
    b4, b5, b6, b7 = q[1, 4], q[1, 5], q[1, 6], q[1, 7]
    c0, c1, c2, c3 = q[2, 0], q[2, 1], q[2, 2], q[2, 3]
    c4, c5, c6, c7 = q[2, 4], q[2, 5], q[2, 6], q[2, 7]
    e0, e1, e2, e3 = q[3, 0], q[3, 1], q[3, 2], q[3, 3]
    e4, e5, e6, e7 = q[3, 4], q[3, 5], q[3, 6], q[3, 7]
    for j in range(kt.shape[1]):
        k0, k1, k2, k3 = kt[0, j], kt[1, j], kt[2, j], kt[3, j]
        k4, k5, k6, k7 = kt[4, j], kt[5, j], kt[6, j], kt[7, j]
        o0[j] = a0 * k0 + a1 * k1 + a2 * k2 + a3 * k3 + a4 * k4 + a5 * k5 + a6 * k6 + a7 * k7
        o1[j] = b0 * k0 + b1 * k1 + b2 * k2 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6 + b7 * k7
        o2[j] = c0 * k0 + c1 * k1 + c2 * k2 + c3 * k3 + c4 * k4 + c5 * k5 + c6 * k6 + c7 * k7
        o3[j] = e0 * k0 + e1 * k1 + e2 * k2 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7


@numba.njit(fastmath=True, cache=True)
def _softmax_values(row, p, bits, vt, out, i, c0, scratch):
    """out[i, c0:c0+8] = softmax(row) . V (V channel-major in vt); returns the row's
    log-sum-exp."""
    s = row.shape[0]
    shift = _row_max(row, s, scratch)
    two_n = bits.view(np.float32)
    for j in range(s):
        e, n = _exp_poly(max(row[j] - shift, np.float32(-87.0)))
        p[j] = e
        bits[j] = (np.int32(n) + np.int32(127)) << np.int32(23)
    tot = np.float32(0.0)
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = np.float32(0.0)
    for j in range(s):
        pj = p[j] * two_n[j]
        tot += pj
        a0 += pj * vt[0, j]
        a1 += pj * vt[1, j]
        a2 += pj * vt[2, j]
        a3 += pj * vt[3, j]
        a4 += pj * vt[4, j]
        a5 += pj * vt[5, j]
        a6 += pj * vt[6, j]
        a7 += pj * vt[7, j]
    inv = np.float32(1.0) / tot
    out[i, c0] = a0 * inv
    out[i, c0 + 1] = a1 * inv
    out[i, c0 + 2] = a2 * inv
    out[i, c0 + 3] = a3 * inv
    out[i, c0 + 4] = a4 * inv
    out[i, c0 + 5] = a5 * inv
    out[i, c0 + 6] = a6 * inv
    out[i, c0 + 7] = a7 * inv
    return shift + np.log(tot)


@numba.njit(parallel=True, fastmath=True, cache=True)
def _forward(qkv, heads, scale, out, lse, parts):
    """out (B, S, d): softmax(Q K^T * scale) V per head; lse (B, heads, S): log-sum-exp of
    each row of scaled scores. qkv (B, S, 3d) holds Q, K, V, head h in channels 8h..8h+7.
    Scores go four query rows at a time; where S is not a multiple of four the last group
    repeats its final row (the same values written twice)."""
    s = qkv.shape[1]
    n = qkv.shape[0] * heads
    for t in prange(parts):  # a part a thread (parts: the threads), its buffers made once
        kt = np.empty((8, s), np.float32)
        vt = np.empty((8, s), np.float32)
        q = np.empty((4, 8), np.float32)
        r0 = np.empty(s, np.float32)
        r1 = np.empty(s, np.float32)
        r2 = np.empty(s, np.float32)
        r3 = np.empty(s, np.float32)
        p = np.empty(s, np.float32)
        bits = np.empty(s, np.int32)
        scratch = np.empty(1, np.int32)
        for bh in range(t * n // parts, (t + 1) * n // parts):
            _forward_head(qkv, bh, heads, scale, out, lse, kt, vt, q, r0, r1, r2, r3, p, bits,
                          scratch)


@numba.njit(fastmath=True, cache=True)
def _forward_head(qkv, bh, heads, scale, out, lse, kt, vt, q, r0, r1, r2, r3, p, bits, scratch):
    """``_forward`` for one (map, head) pair, in the buffers given."""
    s = qkv.shape[1]
    d = qkv.shape[2] // 3
    b = bh // heads
    h = bh - b * heads
    c0 = 8 * h
    _channel_major(qkv, b, d + c0, kt)
    _channel_major(qkv, b, 2 * d + c0, vt)
    ob = out[b]
    for i0 in range(0, s, 4):
        for r in range(4):
            i = min(i0 + r, s - 1)
            for c in range(8):
                q[r, c] = qkv[b, i, c0 + c] * scale
        _scores4(kt, q, r0, r1, r2, r3)
        lse[b, h, i0] = _softmax_values(r0, p, bits, vt, ob, i0, c0, scratch)
        i = min(i0 + 1, s - 1)
        lse[b, h, i] = _softmax_values(r1, p, bits, vt, ob, i, c0, scratch)
        i = min(i0 + 2, s - 1)
        lse[b, h, i] = _softmax_values(r2, p, bits, vt, ob, i, c0, scratch)
        i = min(i0 + 3, s - 1)
        lse[b, h, i] = _softmax_values(r3, p, bits, vt, ob, i, c0, scratch)


@numba.njit(fastmath=True, cache=True)
def _exp_shifted(row, shift, p, bits):
    """p[j] * 2^(bits' exponent) = exp(row[j] - shift[j]): the polynomial part in p, the
    power of two built in ``bits`` (see ``_exp_row``)."""
    for j in range(row.shape[0]):
        e, n = _exp_poly(max(row[j] - shift[j], np.float32(-87.0)))
        p[j] = e
        bits[j] = (np.int32(n) + np.int32(127)) << np.int32(23)


@numba.njit(fastmath=True, cache=True)
def _grad_query(row, lse_i, p, bits, vt, kt, gt, i, di, dq):
    """dq[:8] = sum_j dS_ij K_j for query row i: P_ij = exp(row_j - lse_i),
    dS_ij = P_ij (dO_i . V_j - D_i); gt: dO channel-major."""
    s = row.shape[0]
    two_n = bits.view(np.float32)
    for j in range(s):
        e, n = _exp_poly(max(row[j] - lse_i, np.float32(-87.0)))
        p[j] = e
        bits[j] = (np.int32(n) + np.int32(127)) << np.int32(23)
    g0, g1, g2, g3 = gt[0, i], gt[1, i], gt[2, i], gt[3, i]
    g4, g5, g6, g7 = gt[4, i], gt[5, i], gt[6, i], gt[7, i]
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = np.float32(0.0)
    for j in range(s):
        dp = (g0 * vt[0, j] + g1 * vt[1, j] + g2 * vt[2, j] + g3 * vt[3, j]
              + g4 * vt[4, j] + g5 * vt[5, j] + g6 * vt[6, j] + g7 * vt[7, j])
        ds = p[j] * two_n[j] * (dp - di)
        a0 += ds * kt[0, j]
        a1 += ds * kt[1, j]
        a2 += ds * kt[2, j]
        a3 += ds * kt[3, j]
        a4 += ds * kt[4, j]
        a5 += ds * kt[5, j]
        a6 += ds * kt[6, j]
        a7 += ds * kt[7, j]
    dq[0], dq[1], dq[2], dq[3] = a0, a1, a2, a3
    dq[4], dq[5], dq[6], dq[7] = a4, a5, a6, a7


@numba.njit(fastmath=True, cache=True)
def _grad_key(col, lrow, p, bits, qt, gt, dd, vt, j, dkv):
    """dkv[:8] = sum_i dS_ij Q_i and dkv[8:] = sum_i P_ij dO_i for key column j:
    P_ij = exp(col_i - lse_i); vt: V channel-major."""
    _exp_shifted(col, lrow, p, bits)
    two_n = bits.view(np.float32)
    v0, v1, v2, v3 = vt[0, j], vt[1, j], vt[2, j], vt[3, j]
    v4, v5, v6, v7 = vt[4, j], vt[5, j], vt[6, j], vt[7, j]
    k0 = k1 = k2 = k3 = k4 = k5 = k6 = k7 = np.float32(0.0)
    w0 = w1 = w2 = w3 = w4 = w5 = w6 = w7 = np.float32(0.0)
    for i in range(col.shape[0]):
        pi = p[i] * two_n[i]
        g0, g1, g2, g3 = gt[0, i], gt[1, i], gt[2, i], gt[3, i]
        g4, g5, g6, g7 = gt[4, i], gt[5, i], gt[6, i], gt[7, i]
        dp = g0 * v0 + g1 * v1 + g2 * v2 + g3 * v3 + g4 * v4 + g5 * v5 + g6 * v6 + g7 * v7
        ds = pi * (dp - dd[i])
        k0 += ds * qt[0, i]
        k1 += ds * qt[1, i]
        k2 += ds * qt[2, i]
        k3 += ds * qt[3, i]
        k4 += ds * qt[4, i]
        k5 += ds * qt[5, i]
        k6 += ds * qt[6, i]
        k7 += ds * qt[7, i]
        w0 += pi * g0
        w1 += pi * g1
        w2 += pi * g2
        w3 += pi * g3
        w4 += pi * g4
        w5 += pi * g5
        w6 += pi * g6
        w7 += pi * g7
    dkv[0], dkv[1], dkv[2], dkv[3] = k0, k1, k2, k3
    dkv[4], dkv[5], dkv[6], dkv[7] = k4, k5, k6, k7
    dkv[8], dkv[9], dkv[10], dkv[11] = w0, w1, w2, w3
    dkv[12], dkv[13], dkv[14], dkv[15] = w4, w5, w6, w7


@numba.njit(fastmath=True, cache=True)
def _scores_of_four(src, i0, scale, other, blk, rows):
    """rows[r] = scale * src_(i0+r) . other_j for all j, r < 4 (the last index repeated past
    the end); src and other channel-major (8, S)."""
    s = src.shape[1]
    for r in range(4):
        i = min(i0 + r, s - 1)
        for c in range(8):
            blk[r, c] = src[c, i] * scale
    _scores4(other, blk, rows[0], rows[1], rows[2], rows[3])


@numba.njit(parallel=True, fastmath=True, cache=True)
def _backward(qkv, out, dout, lse, heads, scale, dqkv, parts):
    """dqkv (B, S, 3d), the gradient of sum(dout * out) through ``_forward``.

    With P = softmax(scale Q K^T), dP = dO V^T and D_i = sum_c dO_ic O_ic:
    dS = P * (dP - D), dQ = scale dS K, dK = scale dS^T Q, dV = P^T dO. Pass 1 walks query
    rows (dQ), pass 2 key columns (dK, dV), four at a time for the scores as in
    ``_forward``: each sum is a reduction in registers, and no two threads write one place.
    As ``_forward``, a part of the (map, head) pairs a thread, its buffers made once."""
    s = qkv.shape[1]
    n = qkv.shape[0] * heads
    for t in prange(parts):
        qt = np.empty((8, s), np.float32)
        kt = np.empty((8, s), np.float32)
        vt = np.empty((8, s), np.float32)
        gt = np.empty((8, s), np.float32)  # dO, channel-major
        dd = np.empty(s, np.float32)
        blk = np.empty((4, 8), np.float32)
        rows = np.empty((4, s), np.float32)
        p = np.empty(s, np.float32)
        bits = np.empty(s, np.int32)
        res = np.empty(16, np.float32)
        for bh in range(t * n // parts, (t + 1) * n // parts):
            _backward_head(qkv, out, dout, lse, bh, heads, scale, dqkv, qt, kt, vt, gt, dd,
                           blk, rows, p, bits, res)


@numba.njit(fastmath=True, cache=True)
def _backward_head(qkv, out, dout, lse, bh, heads, scale, dqkv, qt, kt, vt, gt, dd, blk,
                   rows, p, bits, res):
    """``_backward`` for one (map, head) pair, in the buffers given."""
    s = qkv.shape[1]
    d = qkv.shape[2] // 3
    b = bh // heads
    h = bh - b * heads
    c0 = 8 * h
    _channel_major(qkv, b, c0, qt)
    _channel_major(qkv, b, d + c0, kt)
    _channel_major(qkv, b, 2 * d + c0, vt)
    _channel_major(dout, b, c0, gt)
    for i in range(s):
        acc = np.float32(0.0)
        for c in range(8):
            acc += dout[b, i, c0 + c] * out[b, i, c0 + c]
        dd[i] = acc
    lrow = lse[b, h]
    # pass 1: dQ_i = scale * sum_j dS_ij K_j
    for i0 in range(0, s, 4):
        _scores_of_four(qt, i0, scale, kt, blk, rows)
        for r in range(4):
            i = min(i0 + r, s - 1)
            _grad_query(rows[r], lrow[i], p, bits, vt, kt, gt, i, dd[i], res)
            for c in range(8):
                dqkv[b, i, c0 + c] = res[c] * scale
    # pass 2: dK_j = scale * sum_i dS_ij Q_i, dV_j = sum_i P_ij dO_i
    for j0 in range(0, s, 4):
        _scores_of_four(kt, j0, scale, qt, blk, rows)
        for r in range(4):
            j = min(j0 + r, s - 1)
            _grad_key(rows[r], lrow, p, bits, qt, gt, dd, vt, j, res)
            for c in range(8):
                dqkv[b, j, d + c0 + c] = res[c] * scale
                dqkv[b, j, 2 * d + c0 + c] = res[8 + c]


def _threads() -> int:
    n = max(1, min(torch.get_num_threads(), numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(n)
    return n


class _Attention(torch.autograd.Function):
    @staticmethod
    def forward(ctx, qkv: torch.Tensor, heads: int) -> torch.Tensor:
        qkv = qkv.detach().contiguous()
        b, s, three_d = qkv.shape
        out = torch.empty(b, s, three_d // 3, dtype=torch.float32)
        lse = torch.empty(b, heads, s, dtype=torch.float32)
        parts = min(b * heads, _threads())
        _forward(qkv.numpy(), heads, np.float32(1.0 / math.sqrt(HEAD)), out.numpy(),
                 lse.numpy(), parts)
        ctx.heads = heads
        ctx.save_for_backward(qkv, out, lse)
        return out

    @staticmethod
    def backward(ctx, dout: torch.Tensor):
        qkv, out, lse = ctx.saved_tensors
        dout = dout.detach().to(torch.float32).contiguous()
        dqkv = torch.empty_like(qkv)
        parts = min(qkv.shape[0] * ctx.heads, _threads())
        _backward(qkv.numpy(), out.numpy(), dout.numpy(), lse.numpy(), ctx.heads,
                  np.float32(1.0 / math.sqrt(HEAD)), dqkv.numpy(), parts)
        return dqkv, None


def attention_h8(qkv: torch.Tensor, heads: int) -> torch.Tensor:
    """Self-attention of ``qkv`` (B, S, 3d: Q, then K, then V, head h in channels 8h..8h+7
    of each) with ``heads`` heads of size 8: (B, S, d), as
    ``scaled_dot_product_attention`` over the heads, differentiable."""
    if qkv.dim() != 3 or qkv.shape[-1] != 3 * heads * HEAD:
        raise ValueError(f"attention_h8 needs (B, S, {3 * heads * HEAD}) for {heads} heads of "
                         f"size {HEAD}; got {tuple(qkv.shape)}")
    return _Attention.apply(qkv, heads)
