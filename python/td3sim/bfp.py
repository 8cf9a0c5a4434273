"""The accelerator's block-floating-point arithmetic on NumPy arrays and PyTorch (CPU) tensors.

The numbers are td3sim's own C++ (src/numerics/bfp.h states their semantics): quantize() gives
bit for bit what the accelerator's FP-to-BFP converter and back give, gemm() what its systolic
array and fp32 output adder give.

    import numpy as np, td3sim.bfp as bfp
    x = np.random.default_rng(0).standard_normal((256, 300), dtype=np.float32)
    xq = bfp.quantize(x, 12)                       # BFP12, one shared exponent (the paper's)
    xt = bfp.quantize(x, 8, block="tile", tile=16)  # 16 values per exponent along each row
    c = bfp.gemm(x, w, 12)                         # both operands BFP12, exact accumulation
    y = bfp.quantize_ste(tensor, 12)               # PyTorch: BFP forward, identity backward

Arrays are converted to float32 (the accelerator's) and read as 2-D matrices: a 1-D array is
one row. Blocks follow `block`: whole (one exponent for the array), row, column, or tile (`tile`
values along the GEMM's reduction dimension: along a row of a left operand, down a column of a
right one). Stochastic rounding draws from td3sim's generator, seeded by `seed`.
"""

import numpy as np

from . import _native
from ._native import NumberFormat

__all__ = ["NumberFormat", "FP32", "format", "quantize", "encode", "gemm", "quantize_ste",
           "gemm_ste"]

FP32 = NumberFormat(kind="fp32")


def format(mantissa_bits=12, exponent_bits=8, rounding="nearest_even", block="whole", tile=16):
    """A BFP format: the keys of a td3.numerics entry in YAML (docs/numerics.md)."""
    return NumberFormat("bfp", mantissa_bits, exponent_bits, rounding, block, tile)


def _as_format(f, what):
    if isinstance(f, NumberFormat):
        return f
    if isinstance(f, str) and f == "fp32":
        return FP32
    if isinstance(f, (int, np.integer)) and not isinstance(f, bool):
        return format(int(f))
    if isinstance(f, dict):
        return NumberFormat(**{"kind": "bfp", **f})
    raise _native.ConfigError(f"{what} {f!r}: not a format (allowed: a NumberFormat, a mantissa "
                              "width, 'fp32', or a dict of td3.numerics keys)")


def _is_torch(x):
    return type(x).__module__.startswith("torch")


def _to_numpy(x, name):
    if _is_torch(x):
        if x.device.type != "cpu":
            raise _native.ConfigError(f"{name}: a tensor on {x.device} (allowed: a CPU tensor)")
        return x.detach().to(dtype=_torch().float32).contiguous().numpy()
    return np.asarray(x, dtype=np.float32)


def _like(out, x):
    return _torch().from_numpy(out) if _is_torch(x) else out


def _torch():
    import torch
    return torch


def quantize(x, mantissa_bits=12, exponent_bits=8, rounding="nearest_even", block="whole",
             tile=16, operand="left", seed=None, format=None):
    """x rounded to BFP and back to float32 (what the accelerator computes with), x's shape.

    format: a NumberFormat instead of the keywords. operand: left or right, which decides the
    direction of tile blocks. Inf and NaN pass through; -0 becomes +0 (bfp.h).
    """
    f = _as_format(format, "format") if format is not None else NumberFormat(
        "bfp", mantissa_bits, exponent_bits, rounding, block, tile)
    return _like(_native.quantize(_to_numpy(x, "x"), f, operand, seed), x)


def encode(x, mantissa_bits=12, exponent_bits=8, rounding="nearest_even", block="whole", tile=16,
           operand="left", seed=None, format=None):
    """x in BFP: {mantissas (int32, x's rows x cols), exponents (int32, one per block, unbiased),
    block_rows, block_cols, non_finite: [(row, col, value)] of the inf and NaN elements}."""
    f = _as_format(format, "format") if format is not None else NumberFormat(
        "bfp", mantissa_bits, exponent_bits, rounding, block, tile)
    return _native.encode(_to_numpy(x, "x"), f, operand, seed)


def gemm(a, b, formats=12, accumulator_bits=0, seed=None):
    """C = a · b as the accelerator computes it: a (M x K), b (K x N) 2-D.

    formats: one format for both operands, or a pair (left, right); a format is a NumberFormat, a
    mantissa width, 'fp32', or a dict of td3.numerics keys. accumulator_bits: 0 for exact integer
    accumulation, or the width of a saturating accumulator (2 to 64).
    """
    if isinstance(formats, (tuple, list)):
        if len(formats) != 2:
            raise _native.ConfigError("formats: a pair (left, right) or one format")
        left, right = (_as_format(f, "formats") for f in formats)
    else:
        left = right = _as_format(formats, "formats")
    out = _native.gemm(_to_numpy(a, "a"), _to_numpy(b, "b"), left, right, int(accumulator_bits),
                       seed)
    return _like(out, a if _is_torch(a) else b)


_functions = {}


def _autograd():
    """The straight-through autograd functions, made on first use (torch is optional)."""
    if _functions:
        return _functions
    torch = _torch()

    class QuantizeSTE(torch.autograd.Function):
        @staticmethod
        def forward(ctx, x, f, operand, seed):
            return _native_quantize_tensor(x, f, operand, seed)

        @staticmethod
        def backward(ctx, grad):
            return grad, None, None, None

    class GemmSTE(torch.autograd.Function):
        @staticmethod
        def forward(ctx, a, b, left, right, accumulator_bits, seed):
            ctx.save_for_backward(a, b)
            return gemm(a, b, (left, right), accumulator_bits, seed).to(a.dtype)

        @staticmethod
        def backward(ctx, grad):
            a, b = ctx.saved_tensors
            return grad @ b.t(), a.t() @ grad, None, None, None, None

    _functions.update(quantize=QuantizeSTE, gemm=GemmSTE)
    return _functions


def _native_quantize_tensor(x, f, operand, seed):
    return _torch().from_numpy(_native.quantize(_to_numpy(x, "x"), f, operand, seed)).to(x.dtype)


def quantize_ste(x, mantissa_bits=12, exponent_bits=8, rounding="nearest_even", block="whole",
                 tile=16, operand="left", seed=None, format=None):
    """quantize() on a PyTorch tensor with a straight-through gradient: the forward pass sees the
    accelerator's values, the backward pass passes the gradient unchanged (d quantize / dx = 1)."""
    f = _as_format(format, "format") if format is not None else NumberFormat(
        "bfp", mantissa_bits, exponent_bits, rounding, block, tile)
    return _autograd()["quantize"].apply(x, f, operand, seed)


def gemm_ste(a, b, formats=12, accumulator_bits=0, seed=None):
    """gemm() on PyTorch tensors with straight-through gradients: the product is the
    accelerator's, the gradients those of the fp32 product a · b (grad · bᵀ and aᵀ · grad)."""
    if isinstance(formats, (tuple, list)):
        left, right = (_as_format(f, "formats") for f in formats)
    else:
        left = right = _as_format(formats, "formats")
    return _autograd()["gemm"].apply(a, b, left, right, int(accumulator_bits), seed)
