"""The fast inference path: a frozen copy of the U-Net with bfloat16 weights and every
Conv1d run as one GEMM.

Why: planning at B = 1 is bound by reading the weights (263M of them per denoising step
in the paper preset), and PyTorch's CPU Conv1d at these shapes (length 4-16, 512-2048
channels) reaches a fraction of the matmul bandwidth. A convolution of x (C, L) with kernel
W (O, C, k) is the matmul y = W' cols(x), W' = W reshaped to (O, C k) and cols(x) the
(C k, L) matrix of zero-padded sliding windows: the same math, but it goes through the
(AMX-backed, on this CPU) bf16 GEMM. Accuracy: bf16 keeps 8 bits of mantissa, so
activations carry ~0.4% relative error; benchmarks/planner.py reports the chunk difference
against the float32 eager path.
"""

from __future__ import annotations

import copy

import torch
from torch import nn
from torch.nn import functional as F


def conv1d_gemm(
    x: torch.Tensor,
    weight: torch.Tensor,
    bias: torch.Tensor | None,
    kernel: int,
    stride: int,
    pad: int,
) -> torch.Tensor:
    """Conv1d of x (B, C, L) with weight (O, C * k) as one 2-D matmul: (B, C, L) -> (B, O, L').
    The columns are flattened to (B L', C k) explicitly: a 3-D non-contiguous input would
    send F.linear through a batched matmul that copies the weight on every call."""
    if pad:
        x = F.pad(x, (pad, pad))
    b = x.shape[0]
    if kernel == 1 and stride == 1:
        cols = x.transpose(1, 2).reshape(-1, x.shape[1])
    else:
        unfolded = x.unfold(2, kernel, stride)  # (B, C, L', k)
        cols = unfolded.permute(0, 2, 1, 3).reshape(-1, x.shape[1] * kernel)
    out = F.linear(cols, weight, bias)  # (B L', O)
    return out.reshape(b, -1, weight.shape[0]).transpose(1, 2)


class TrainableGemmConv1d(nn.Conv1d):
    """An nn.Conv1d (same parameters and state-dict keys) whose forward is ``conv1d_gemm``:
    on CPUs the matmul path is 1.2-3x faster than the native convolution at the U-Net's
    shapes, forward and backward (benchmarks/planner.py)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        w = self.weight.reshape(self.out_channels, -1)
        return conv1d_gemm(x, w, self.bias, self.kernel_size[0], self.stride[0], self.padding[0])


class GemmConv1d(nn.Module):
    """A frozen Conv1d (groups 1, dilation 1) evaluated as unfold + F.linear, with its
    weight stored pre-reshaped in the inference dtype."""

    def __init__(self, conv: nn.Conv1d, dtype: torch.dtype):
        super().__init__()
        if conv.groups != 1 or conv.dilation[0] != 1 or not isinstance(conv.padding[0], int):
            raise ValueError("GemmConv1d supports groups 1, dilation 1, integer padding")
        self.kernel, self.stride, self.pad = conv.kernel_size[0], conv.stride[0], conv.padding[0]
        w = conv.weight.detach().reshape(conv.out_channels, -1).to(dtype).contiguous()
        self.register_buffer("weight", w)
        bias = conv.bias.detach().to(dtype) if conv.bias is not None else None
        self.register_buffer("bias", bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, L) -> (B, O, L')
        return conv1d_gemm(x, self.weight, self.bias, self.kernel, self.stride, self.pad)


class GemmConvTranspose1d(nn.Module):
    """A frozen ConvTranspose1d (groups 1, dilation 1, no output padding) as one matmul and
    k strided adds: z = x^T W (W as (C, O k)), y[:, s l + j - p] += z[l, :, j]."""

    def __init__(self, conv: nn.ConvTranspose1d, dtype: torch.dtype):
        super().__init__()
        if conv.groups != 1 or conv.dilation[0] != 1 or conv.output_padding[0] != 0:
            raise ValueError("GemmConvTranspose1d supports groups 1, dilation 1, no output_padding")
        self.kernel, self.stride, self.pad = conv.kernel_size[0], conv.stride[0], conv.padding[0]
        self.out_channels = conv.out_channels
        # (C, O, k) -> (O k, C) so that F.linear gives (B L, O k)
        w = conv.weight.detach().permute(1, 2, 0).reshape(-1, conv.in_channels)
        self.register_buffer("weight", w.to(dtype).contiguous())
        bias = conv.bias.detach().to(dtype) if conv.bias is not None else None
        self.register_buffer("bias", bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, L) -> (B, O, L_out)
        b, _, length = x.shape
        k, s, o = self.kernel, self.stride, self.out_channels
        z = F.linear(x.transpose(1, 2).reshape(b * length, -1), self.weight)
        z = z.reshape(b, length, o, k)
        full = x.new_zeros(b, o, (length - 1) * s + k)
        for j in range(k):
            full[:, :, j : j + s * (length - 1) + 1 : s] += z[:, :, :, j].transpose(1, 2)
        out = full[:, :, self.pad : full.shape[2] - self.pad]
        if self.bias is not None:
            out = out + self.bias[None, :, None]
        return out


def inference_copy(module: nn.Module, dtype: torch.dtype = torch.bfloat16) -> nn.Module:
    """A frozen deep copy in ``dtype`` with every Conv1d and ConvTranspose1d run as GEMMs."""
    net = copy.deepcopy(module).to(dtype).eval()
    for parent in list(net.modules()):
        for name, child in list(parent.named_children()):
            if type(child) in (nn.Conv1d, TrainableGemmConv1d):
                setattr(parent, name, GemmConv1d(child, dtype))
            elif type(child) is nn.ConvTranspose1d:
                setattr(parent, name, GemmConvTranspose1d(child, dtype))
    for p in net.parameters():
        p.requires_grad_(False)
    return net
