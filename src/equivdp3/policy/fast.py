"""The fast inference paths: a frozen copy of the U-Net with every Conv1d run as one GEMM,
its weights in bfloat16 or, for the large convolutions, int8.

Why: planning at B = 1 is bound by reading the weights (263M of them per denoising step
in the paper preset), and PyTorch's CPU Conv1d at these shapes (length 4-16, 512-2048
channels) reaches a fraction of the matmul bandwidth. A convolution of x (C, L) with kernel
W (O, C, k) is the matmul y = W' cols(x), W' = W reshaped to (O, C k) and cols(x) the
(C k, L) matrix of zero-padded sliding windows: the same math, but it goes through a GEMM.

- ``bf16``: every weight in bfloat16 (8 bits of mantissa, ~0.4 % relative error per
  activation); fast where the CPU multiplies bf16 natively (AMX, AVX512-BF16), emulated
  and slower than float32 elsewhere.
- ``int8``: the convolutions that hold the weights (at least ``int8_min_share()`` of the
  largest one's) store int8 weights with one scale per output channel and run through
  torch's quantised dynamic linear (FBGEMM: it quantises each input on the fly and
  accumulates in int32), a kernel every x86-64 CPU with AVX2 has. A quarter of the float32
  bytes. The small layers at the full horizon resolution, the FiLM and step-embedding
  layers stay float32: quantising them too doubled the chunk error for a few % more speed
  (benchmarks/planner.py). Without VNNI the inputs keep 7 bits (``Int8Matmul``), which
  doubles their round-off: there only the convolutions of at least 0.3 of the largest go
  int8 (measured on an AVX2-only EPYC, paper preset: chunk difference 0.021-0.025 at 0.1,
  0.008 at 0.3, for 1.6x the time).

benchmarks/planner.py reports each path's chunk difference against the float32 eager path.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Callable

import torch
from torch import nn
from torch.nn import functional as F

from equivdp3.machine import has_cpu_flag

# int8 for the convolutions with >= this share of the largest one's weights (module docstring)
INT8_MIN_SHARE = {"8-bit inputs": 0.1, "7-bit inputs": 0.3}
INT8_ENGINES = ("x86", "fbgemm")  # torch's quantised engines with the dynamic int8 linear


def conv1d_gemm(
    x: torch.Tensor,
    matmul: Callable[[torch.Tensor], torch.Tensor],
    kernel: int,
    stride: int,
    pad: int,
) -> torch.Tensor:
    """Conv1d of x (B, C, L) as one 2-D matmul, ``matmul`` mapping the columns (B L', C k)
    to (B L', O): (B, C, L) -> (B, O, L'). The columns are flattened explicitly: a 3-D
    non-contiguous input would send F.linear through a batched matmul that copies the
    weight on every call."""
    if pad:
        x = F.pad(x, (pad, pad))
    b = x.shape[0]
    if kernel == 1 and stride == 1:
        cols = x.transpose(1, 2).reshape(-1, x.shape[1])
    else:
        unfolded = x.unfold(2, kernel, stride)  # (B, C, L', k)
        cols = unfolded.permute(0, 2, 1, 3).reshape(-1, x.shape[1] * kernel)
    out = matmul(cols)  # (B L', O)
    return out.reshape(b, -1, out.shape[-1]).transpose(1, 2)


class TrainableGemmConv1d(nn.Conv1d):
    """An nn.Conv1d (same parameters and state-dict keys) whose forward is ``conv1d_gemm``:
    on CPUs the matmul path is 1.2-3x faster than the native convolution at the U-Net's
    shapes, forward and backward (benchmarks/planner.py)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        w = self.weight.reshape(self.out_channels, -1)
        k, stride, pad = self.kernel_size[0], self.stride[0], self.padding[0]
        return conv1d_gemm(x, lambda cols: F.linear(cols, w, self.bias), k, stride, pad)


class DenseMatmul(nn.Module):
    """cols (M, K) -> (M, O) with a frozen (O, K) weight in the inference dtype."""

    def __init__(self, weight: torch.Tensor, bias: torch.Tensor | None, dtype: torch.dtype):
        super().__init__()
        self.register_buffer("weight", weight.detach().to(dtype).contiguous())
        self.register_buffer("bias", None if bias is None else bias.detach().to(dtype))

    def forward(self, cols: torch.Tensor) -> torch.Tensor:
        return F.linear(cols, self.weight, self.bias)


def int8_available() -> bool:
    return any(e in torch.backends.quantized.supported_engines for e in INT8_ENGINES)


def int8_reduced_range() -> bool:
    """Whether FBGEMM's int8 inputs keep 7 bits on this CPU (see ``Int8Matmul``)."""
    return not has_cpu_flag("avx512_vnni")


def int8_min_share() -> float:
    return INT8_MIN_SHARE["7-bit inputs" if int8_reduced_range() else "8-bit inputs"]


class Int8Matmul(nn.Module):
    """cols (M, K) float32 -> (M, O) float32 through FBGEMM's dynamic int8 linear, with the
    (O, K) weight stored as int8 and one float scale per output channel (symmetric, the
    channel's largest magnitude at 127). Without VNNI, FBGEMM's AVX2 kernel sums pairs of
    u8 x s8 products in int16, which can saturate: there the inputs keep 7 bits
    (``reduce_range``), as torch's own dynamic quantisation does."""

    def __init__(self, weight: torch.Tensor, bias: torch.Tensor | None):
        super().__init__()
        if not int8_available():
            raise RuntimeError(
                "the int8 path needs torch's x86/fbgemm quantised engine, which this torch "
                f"build lacks (engines: {torch.backends.quantized.supported_engines})"
            )
        w = weight.detach().float()
        scale = (w.abs().amax(dim=1).clamp_min(1e-12) / 127.0).double()
        zero = torch.zeros(w.shape[0], dtype=torch.long)
        with warnings.catch_warnings():  # deprecated for torchao, present in the pinned torch
            warnings.simplefilter("ignore", UserWarning)
            q = torch.quantize_per_channel(w, scale, zero, 0, torch.qint8)
        b = None if bias is None else bias.detach().float().contiguous()
        self.packed = torch.ops.quantized.linear_prepack(q, b)
        self.reduce_range = int8_reduced_range()
        self.weight_bytes = w.numel() + 4 * w.shape[0] + (0 if b is None else 4 * b.numel())

    def forward(self, cols: torch.Tensor) -> torch.Tensor:
        return torch.ops.quantized.linear_dynamic(
            cols.float().contiguous(), self.packed, self.reduce_range
        )


def frozen_matmul(weight: torch.Tensor, bias: torch.Tensor | None, dtype) -> nn.Module:
    """``Int8Matmul`` for ``dtype`` torch.int8 (activations stay float32), else dense."""
    if dtype is torch.int8:
        return Int8Matmul(weight, bias)
    return DenseMatmul(weight, bias, dtype)


class GemmConv1d(nn.Module):
    """A frozen Conv1d (groups 1, dilation 1) evaluated as unfold + one matmul, with its
    weight stored pre-reshaped in the inference dtype (``frozen_matmul``)."""

    def __init__(self, conv: nn.Conv1d, dtype: torch.dtype):
        super().__init__()
        if conv.groups != 1 or conv.dilation[0] != 1 or not isinstance(conv.padding[0], int):
            raise ValueError("GemmConv1d supports groups 1, dilation 1, integer padding")
        self.kernel, self.stride, self.pad = conv.kernel_size[0], conv.stride[0], conv.padding[0]
        w = conv.weight.detach().reshape(conv.out_channels, -1)
        self.matmul = frozen_matmul(w, conv.bias, dtype)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, L) -> (B, O, L')
        return conv1d_gemm(x, self.matmul, self.kernel, self.stride, self.pad)


class GemmConvTranspose1d(nn.Module):
    """A frozen ConvTranspose1d (groups 1, dilation 1, no output padding) as one matmul and
    k strided adds: z = x^T W (W as (C, O k)), y[:, s l + j - p] += z[l, :, j]."""

    def __init__(self, conv: nn.ConvTranspose1d, dtype: torch.dtype):
        super().__init__()
        if conv.groups != 1 or conv.dilation[0] != 1 or conv.output_padding[0] != 0:
            raise ValueError("GemmConvTranspose1d supports groups 1, dilation 1, no output_padding")
        self.kernel, self.stride, self.pad = conv.kernel_size[0], conv.stride[0], conv.padding[0]
        self.out_channels = conv.out_channels
        # (C, O, k) -> (O k, C) so that the matmul gives (B L, O k)
        w = conv.weight.detach().permute(1, 2, 0).reshape(-1, conv.in_channels)
        self.matmul = frozen_matmul(w, None, dtype)
        bias = conv.bias.detach().to(x_dtype(dtype)) if conv.bias is not None else None
        self.register_buffer("bias", bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, L) -> (B, O, L_out)
        b, _, length = x.shape
        k, s, o = self.kernel, self.stride, self.out_channels
        z = self.matmul(x.transpose(1, 2).reshape(b * length, -1))
        z = z.reshape(b, length, o, k)
        full = x.new_zeros(b, o, (length - 1) * s + k)
        for j in range(k):
            full[:, :, j : j + s * (length - 1) + 1 : s] += z[:, :, :, j].transpose(1, 2)
        out = full[:, :, self.pad : full.shape[2] - self.pad]
        if self.bias is not None:
            out = out + self.bias[None, :, None]
        return out


def x_dtype(dtype: torch.dtype) -> torch.dtype:
    """The activations' dtype on a path whose large weights are ``dtype``."""
    return torch.float32 if dtype is torch.int8 else dtype


def inference_copy(module: nn.Module, dtype: torch.dtype = torch.bfloat16) -> nn.Module:
    """A frozen deep copy with every Conv1d and ConvTranspose1d run as a GEMM: in ``dtype``
    throughout, or for ``torch.int8`` the convolutions of at least ``int8_min_share()`` of the
    largest one's weights in int8 and everything else float32 (module docstring)."""
    min_share = int8_min_share()
    net = copy.deepcopy(module).to(x_dtype(dtype)).eval()
    convs = (nn.Conv1d, TrainableGemmConv1d, nn.ConvTranspose1d)
    largest = max((m.weight.numel() for m in net.modules() if type(m) in convs), default=0)
    for parent in list(net.modules()):
        for name, child in list(parent.named_children()):
            if type(child) not in convs:
                continue
            layer_dtype = dtype
            if dtype is torch.int8 and child.weight.numel() < min_share * largest:
                layer_dtype = torch.float32
            wrap = GemmConvTranspose1d if type(child) is nn.ConvTranspose1d else GemmConv1d
            setattr(parent, name, wrap(child, layer_dtype))
    for p in net.parameters():
        p.requires_grad_(False)
    return net


PATH_DTYPES = {"fp32": None, "bf16": torch.bfloat16, "int8": torch.int8}


def path_copy(unet: nn.Module, precision: str) -> nn.Module | None:
    """The frozen copy a path plans with (None: the live float32 U-Net itself)."""
    dtype = PATH_DTYPES[precision]
    return None if dtype is None else inference_copy(unet, dtype)


def weight_bytes(net: nn.Module) -> int:
    """Bytes of weights one forward pass reads (int8 layers: their packed weights)."""
    dense = sum(t.numel() * t.element_size() for t in (*net.parameters(), *net.buffers()))
    return dense + sum(m.weight_bytes for m in net.modules() if isinstance(m, Int8Matmul))


@torch.inference_mode()
def time_paths(
    unet: nn.Module, candidates: list[str], inputs: tuple, rounds: int = 3
) -> dict[str, float]:
    """Median seconds of one U-Net call per path, the paths interleaved round by round so
    that a neighbour's load falls on all of them alike."""
    import statistics
    import time

    nets = {p: path_copy(unet, p) or unet.eval() for p in candidates}
    times: dict[str, list[float]] = {p: [] for p in candidates}
    for p, net in nets.items():  # warm-up: first calls allocate and pack
        net(*cast_inputs(inputs, p))
    for _ in range(rounds):
        for p, net in nets.items():
            args = cast_inputs(inputs, p)
            t = time.perf_counter()
            net(*args)
            times[p].append(time.perf_counter() - t)
    return {p: statistics.median(ts) for p, ts in times.items()}


def cast_inputs(inputs: tuple, precision: str) -> tuple:
    """(x, step, cond) in the activations' dtype of ``precision``."""
    dtype = torch.bfloat16 if precision == "bf16" else torch.float32
    x, step, cond = inputs
    return x.to(dtype), step, cond.to(dtype)
