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


class GemmConv1d(nn.Module):
    """A Conv1d (groups 1, dilation 1) evaluated as unfold + F.linear."""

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
        if self.kernel == 1 and self.stride == 1 and self.pad == 0:
            return F.linear(x.transpose(1, 2), self.weight, self.bias).transpose(1, 2)
        if self.pad:
            x = F.pad(x, (self.pad, self.pad))
        cols = x.unfold(2, self.kernel, self.stride)  # (B, C, L', k)
        b, c, length, k = cols.shape
        cols = cols.permute(0, 2, 1, 3).reshape(b, length, c * k)
        return F.linear(cols, self.weight, self.bias).transpose(1, 2)


def inference_copy(module: nn.Module, dtype: torch.dtype = torch.bfloat16) -> nn.Module:
    """A frozen deep copy in ``dtype`` with every plain Conv1d replaced by a GemmConv1d."""
    net = copy.deepcopy(module).to(dtype).eval()
    for parent in list(net.modules()):
        for name, child in list(parent.named_children()):
            if type(child) is nn.Conv1d:
                setattr(parent, name, GemmConv1d(child, dtype))
    for p in net.parameters():
        p.requires_grad_(False)
    return net
