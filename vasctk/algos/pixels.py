"""The DSAC-AE pixel networks: the encoder (stride-2 convolutions, fused with their ReLU on
CPU), the decoder (transposed convolutions with their own backward) and the precision they
run in (fp32 or bf16 under autocast).

Shapes follow the DSAC-AE paper (Table I, Fig. 3): encoder channels 2→16→32→64→64, decoder
64→64→32→16→2.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import logging
import math
import typing
from itertools import pairwise

import torch
import torch.nn.functional as F
from torch import nn

log = logging.getLogger(__name__)


def resolve_precision(precision: str, device: torch.device) -> str:
    """``auto``: bf16 on a GPU that supports it and on a CPU with AMX tiles (measured there:
    2.1x the fp32 update at Table I, `make bench`), fp32 elsewhere. On CPUs with AVX-512 BF16
    but no AMX bf16 was not measured, so ``auto`` keeps fp32 there."""
    if precision != "auto":
        if precision == "bf16" and device.type == "cpu" and not bf16_runs_natively(device):
            log.warning(
                "algo.precision=bf16 on a CPU without oneDNN's bf16 kernels (no AVX-512): "
                "bf16 is emulated here, hundreds of times slower than fp32 in matrix "
                "products; use algo.precision=auto or fp32"
            )
        return precision
    if device.type == "cuda":
        return "bf16" if bf16_runs_natively(device) else "fp32"
    if device.type == "cpu":
        has_amx = getattr(torch.cpu, "_is_amx_tile_supported", lambda: False)()
        return "bf16" if has_amx and torch.backends.mkldnn.is_available() else "fp32"
    return "fp32"


def mixed_precision(device_type: str, precision: str) -> contextlib.AbstractContextManager:
    """``bf16``: autocast convolutions and linear layers to bfloat16 (weights stay fp32, and so
    do the losses, which read the ``.float()`` outputs). On CPUs with AMX or AVX-512 BF16 the
    matrix units run bf16 several times faster than fp32 (issue "learner speed on CPU")."""
    return torch.autocast(device_type, dtype=torch.bfloat16, enabled=precision == "bf16")


def _conv_out(size: int, stride: int) -> int:
    return (size - 3) // stride + 1


class PixelEncoder(nn.Module):
    """2 × H × W binary images → an embedding of ``feature_dim`` (SAC-AE style).

    3 × 3 convolutions with stride 2 (so a 140 px image is 7 × 7 after four layers), then a
    linear layer, LayerNorm and tanh: the bounded embedding SAC-AE found stable to share
    between critic and decoder. Convolutions run channels-last (oneDNN's fast layout on
    CPU); with ``precision="bf16"`` they and the linear layer run in bfloat16, LayerNorm and
    tanh in fp32.
    """

    def __init__(
        self, image_size: int, channels: list[int], feature_dim: int, precision: str = "fp32"
    ) -> None:
        super().__init__()
        self.precision = precision
        convs: list[nn.Module] = []
        self.sizes = [image_size]
        for c_in, c_out in pairwise(channels):
            convs += [nn.Conv2d(c_in, c_out, 3, stride=2), nn.ReLU()]
            self.sizes.append(_conv_out(self.sizes[-1], 2))
        self.convs = nn.Sequential(*convs)
        self.out_channels = channels[-1]
        n_flat = channels[-1] * self.sizes[-1] ** 2
        self.head = nn.Sequential(
            nn.Linear(n_flat, feature_dim), nn.LayerNorm(feature_dim), nn.Tanh()
        )
        self.feature_dim: int = feature_dim
        self.memory_format = torch.channels_last
        # Module.to takes a memory format (torch's stubs do not say so)
        self.to(memory_format=self.memory_format)  # type: ignore[call-overload]

        self.fused = True  # conv + ReLU in one oneDNN call where it can (CPU)

    def prepare(self, obs: torch.Tensor) -> torch.Tensor:
        """{0, 1} uint8 images cast (exactly, in either precision) and laid out channels-last
        in one pass, on the device. ``forward`` does it too; an update that encodes o_{t+1}
        twice (online and target encoder) prepares it once."""
        dtype = torch.bfloat16 if self.precision == "bf16" else torch.float32
        return obs.to(dtype=dtype, memory_format=self.memory_format)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = self.prepare(obs)  # a no-op on a prepared batch
        linear, norm, squash = self.head[0], self.head[1], self.head[2]
        with mixed_precision(x.device.type, self.precision):
            # (conv, ReLU) pairs; the modules keep their names
            for conv in typing.cast(list[nn.Conv2d], list(self.convs)[::2]):
                x = conv_relu(conv, x) if self.fused else torch.relu(conv(x))
            h = linear(x.flatten(1))
        return squash(norm(h.float()))


def _compute_dtype(x: torch.Tensor) -> torch.dtype:
    device = x.device.type
    return torch.get_autocast_dtype(device) if torch.is_autocast_enabled(device) else x.dtype


@functools.cache
def _onednn_bf16() -> bool:
    return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())


def bf16_runs_natively(device: torch.device) -> bool:
    """Whether bf16 convolutions and matrix products have kernels on ``device``: a GPU that
    supports bf16, or a CPU with AVX-512 (oneDNN's bf16 path). Elsewhere PyTorch emulates
    them, hundreds of times slower than fp32 (`make bench`, key
    ``learning_emulated_bf16_matmul_gflops``)."""
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported()
    return device.type == "cpu" and torch.backends.mkldnn.is_available() and _onednn_bf16()


def conv_relu(conv: nn.Conv2d, x: torch.Tensor) -> torch.Tensor:
    """relu(conv(x)); on CPU with oneDNN in one pass (``_ConvReLU``), elsewhere the two
    ops. Casts as autocast would: the weights to the compute dtype, fp32 masters kept."""
    dtype = _compute_dtype(x)
    fusable = (
        x.device.type == "cpu"
        and torch.backends.mkldnn.is_available()
        # oneDNN's bf16 kernels need AVX-512 (or AVX-NE-CONVERT) and raise without them;
        # the unfused ops fall back to PyTorch's own bf16 convolution there
        and (dtype == torch.float32 or (dtype == torch.bfloat16 and _onednn_bf16()))
        and conv.padding == (0, 0)
        and conv.dilation == (1, 1)
        and conv.groups == 1
        and conv.bias is not None
    )
    if not fusable:
        return torch.relu(conv(x))
    assert conv.bias is not None  # fusable says so
    return _ConvReLU.apply(
        x.to(dtype), conv.weight.to(dtype), conv.bias.to(dtype), list(conv.stride)
    )


class _ConvReLU(torch.autograd.Function):
    """y = relu(W ⋆ x + b) with the ReLU as oneDNN's post-op of the convolution (the kernel
    writes y once instead of writing W ⋆ x + b and reading it back: 1.3-1.6x faster per
    layer at Table I), backward ∂L/∂(W ⋆ x + b) = ∂L/∂y · [y > 0] into the convolution's
    own backward. The same numbers as nn.Conv2d followed by nn.ReLU."""

    @staticmethod
    def forward(ctx, x, weight, bias, stride):
        y = torch.ops.mkldnn._convolution_pointwise(
            x, weight, bias, [0, 0], stride, [1, 1], 1, "relu", [None], ""
        )
        ctx.save_for_backward(x, weight, y)
        ctx.stride = stride
        return y

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad_y):
        x, weight, y = ctx.saved_tensors
        grad_pre = torch.ops.aten.threshold_backward(grad_y.to(y.dtype), y, 0)
        grad_x, grad_w, grad_b = torch.ops.aten.convolution_backward(
            grad_pre, x, weight, [weight.shape[0]], ctx.stride, [0, 0], [1, 1], False, [0, 0],
            1, list(ctx.needs_input_grad[:3]),
        )  # fmt: skip
        return grad_x, grad_w, grad_b, None


def for_export(module: nn.Module) -> nn.Module:
    """A copy of ``module`` in fp32 and the standard memory layout: graph exporters
    (torch.export for ONNX) fail on a channels-last conversion with a dynamic batch size."""
    module = copy.deepcopy(module).to(memory_format=torch.contiguous_format)  # type: ignore[call-overload]
    for m in module.modules():
        if isinstance(m, PixelEncoder):
            m.memory_format, m.precision, m.fused = torch.contiguous_format, "fp32", False
    return module


class _TransposedConv(torch.autograd.Function):
    """y = conv_transpose2d(x, W): the adjoint of the strided convolution c(·; W), computed
    the usual way forward, and backward through that convolution itself:

        ∂L/∂x = c(∂L/∂y; W),    ∂L/∂W = ∂/∂W ⟨c(∂L/∂y; W), x⟩ (c's weight gradient with
        ∂L/∂y as its input and x as its output gradient),    ∂L/∂b = Σ ∂L/∂y.

    The same numbers as ConvTranspose2d's own backward; oneDNN's weight gradient of a
    transposed convolution ran 5-10x slower than that of the convolution it transposes
    (131 against 14 ms for the 32→16 layer at Table I, bf16, AMX)."""

    @staticmethod
    def forward(ctx, x, weight, bias, stride, output_padding):
        ctx.save_for_backward(x, weight)
        ctx.stride, ctx.has_bias = stride, bias is not None
        with torch.autocast(x.device.type, enabled=False):  # the caller chose the dtype
            return F.conv_transpose2d(x, weight, bias, stride, output_padding=output_padding)

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad_y):
        x, weight = ctx.saved_tensors
        grad_y = grad_y.to(x.dtype)
        grad_x = grad_w = grad_b = None
        if ctx.needs_input_grad[0]:
            grad_x = F.conv2d(grad_y, weight, stride=ctx.stride)
        if ctx.needs_input_grad[1]:
            grad_w = torch.ops.aten.convolution_backward(
                x, grad_y, weight, None, list(ctx.stride), [0, 0], [1, 1], False, [0, 0], 1,
                [False, True, False],
            )[1]  # fmt: skip
        if ctx.has_bias and ctx.needs_input_grad[2]:
            grad_b = grad_y.sum((0, 2, 3))
        return grad_x, grad_w, grad_b, None, None


class UpConv(nn.ConvTranspose2d):
    """ConvTranspose2d (no padding, no dilation, one group) with ``_TransposedConv``'s
    backward; the same parameters, so checkpoints load either way."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # type: ignore[override]  # no output_size
        dtype = _compute_dtype(x)
        bias = self.bias.to(dtype) if self.bias is not None else None
        return _TransposedConv.apply(
            x.to(dtype), self.weight.to(dtype), bias, self.stride, self.output_padding
        )


class PixelDecoder(nn.Module):
    """Embedding → logits of the 2 × H × W images (sigmoid gives the reconstruction ô)."""

    def __init__(self, encoder: PixelEncoder, channels: list[int]) -> None:
        super().__init__()
        self.start = (channels[0], encoder.sizes[-1], encoder.sizes[-1])
        self.fc = nn.Linear(encoder.feature_dim, math.prod(self.start))
        sizes = encoder.sizes[::-1]  # the spatial sizes to climb back through
        layers: list[nn.Module] = []
        n = len(channels) - 1
        for i, (c_in, c_out) in enumerate(pairwise(channels)):
            src, dst = sizes[i], sizes[i + 1]
            pad = dst - ((src - 1) * 2 + 3)
            layers.append(UpConv(c_in, c_out, 3, stride=2, output_padding=pad))
            if i < n - 1:
                layers.append(nn.ReLU())
        self.deconvs = nn.Sequential(*layers)
        self.precision = encoder.precision
        self.to(memory_format=torch.channels_last)  # type: ignore[call-overload]

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        with mixed_precision(h.device.type, self.precision):
            x = torch.relu(self.fc(h)).view(-1, *self.start)
            logits = self.deconvs(x.contiguous(memory_format=torch.channels_last))
        return logits.float()
