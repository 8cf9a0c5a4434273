"""td3sim.bfp: bit for bit the library's BFP arithmetic (the C++ path, bfp_npy) and the semantics
of src/numerics/bfp.h (a NumPy reference written from them), on NumPy arrays and PyTorch tensors."""

import os
import subprocess

import numpy as np
import pytest

import td3sim
from td3sim import bfp

BFP_NPY = os.environ.get("TD3SIM_BFP_NPY") or os.path.join(
    os.environ.get("TD3SIM_BUILD_DIR", "build/release"), "python", "bfp_npy")


def bits(x):
    return np.ascontiguousarray(x, dtype=np.float32).view(np.uint32)


def assert_same_bits(a, b):
    assert a.shape == b.shape
    different = np.flatnonzero(bits(a).ravel() != bits(b).ravel())
    assert different.size == 0, f"{different.size} values differ, first at {different[:5]}"


def cxx_quantize(tmp_path, x, m, e, rounding, block, tile, operand, seed):
    src, dst = tmp_path / "x.npy", tmp_path / "q.npy"
    np.save(src, np.ascontiguousarray(x, dtype=np.float32))
    subprocess.run([BFP_NPY, "quantize", src, dst, str(m), str(e), rounding, block, str(tile),
                    operand, str(-1 if seed is None else seed)], check=True)
    return np.load(dst).reshape(x.shape)


def cxx_gemm(tmp_path, a, b, m, e, rounding, block, tile, accumulator, seed):
    pa, pb, pc = tmp_path / "a.npy", tmp_path / "b.npy", tmp_path / "c.npy"
    np.save(pa, a)
    np.save(pb, b)
    subprocess.run([BFP_NPY, "gemm", pa, pb, pc, str(m), str(e), rounding, block, str(tile),
                    str(accumulator), str(-1 if seed is None else seed)], check=True)
    return np.load(pc)


# ---- a NumPy reference, written from bfp.h's REPRESENTATION ... RANGE LIMITS -------------------

def reference_block(v, m, e, rounding):
    """One block's values (float32, any shape) quantized and dequantized."""
    e_min, e_max = 2 - 2 ** (e - 1), 2 ** (e - 1) - 1
    x = v.astype(np.float64)
    finite = np.isfinite(x)
    largest = np.max(np.abs(x[finite]), initial=0.0)
    if largest == 0:
        exponent = e_min
    else:
        exponent = int(np.frexp(largest)[1]) - 1  # floor(log2 largest)
        exponent = min(max(exponent, e_min), e_max)
    limit = 2 ** m - 1

    def mantissas(exp):
        scaled = np.where(finite, x, 0.0) * 2.0 ** (m - 1 - exp)
        q = np.rint(scaled) if rounding == "nearest_even" else np.trunc(scaled)
        return np.clip(q, -2.0 ** 62, 2.0 ** 62).astype(np.int64)  # saturates below

    q = mantissas(exponent)
    if np.any(np.abs(q) > limit):  # the carry goes into the exponent, or saturates at e_max
        if exponent < e_max and largest < 2.0 ** (e_max + 1):
            exponent += 1
            q = mantissas(exponent)
        q = np.clip(q, -limit, limit)
    out = (q.astype(np.float64) * 2.0 ** (exponent - m + 1)).astype(np.float32)
    return np.where(finite, out, v)  # inf and NaN kept, payload included


def reference(x, m, e=8, rounding="nearest_even", block="whole", tile=16, operand="left"):
    x = np.atleast_2d(np.asarray(x, dtype=np.float32))
    out = np.empty_like(x)
    rows, cols = x.shape
    if block == "whole":
        shapes = [(slice(None), slice(None))]
    elif block == "row":
        shapes = [(slice(i, i + 1), slice(None)) for i in range(rows)]
    elif block == "column":
        shapes = [(slice(None), slice(j, j + 1)) for j in range(cols)]
    elif operand == "left":  # tiles along each row
        shapes = [(slice(i, i + 1), slice(t, t + tile)) for i in range(rows)
                  for t in range(0, cols, tile)]
    else:  # tiles down each column
        shapes = [(slice(t, t + tile), slice(j, j + 1)) for j in range(cols)
                  for t in range(0, rows, tile)]
    for s in shapes:
        out[s] = reference_block(x[s], m, e, rounding)
    return out


def nan_with_payload(payload):
    return np.array([0x7FC00000 | payload], dtype=np.uint32).view(np.float32)[0]


def edge_cases():
    """Blocks that reach every rule: zeros, subnormals, inf and NaN, overflow and saturation."""
    rng = np.random.default_rng(7)
    cases = {
        "zeros": np.zeros((4, 6), np.float32),
        "negative zeros": -np.zeros((3, 5), np.float32),
        "subnormals": (rng.standard_normal((5, 7)) * 1e-41).astype(np.float32),
        "tiny and huge": np.array([[1e-45, -3e38, 2.5e-39, 1.0], [7.0, -1e-30, 3.4e38, 0.0]],
                                  np.float32),
        "non-finite": np.array([[np.inf, 1.5, -np.inf, nan_with_payload(0x123)],
                                [0.25, np.nan, -2.0, 1e-20]], np.float32),
        "all non-finite": np.array([[np.inf, np.nan], [-np.inf, np.nan]], np.float32),
        # 2^m - 1/2 quanta below a power of two: rounding up carries into the exponent.
        "carry": np.array([[1.999, 1.9999999, -1.99999, 0.5, 0.0001]], np.float32),
        "ties": (np.arange(-8, 9, dtype=np.float32) / 8 + 0.0625).reshape(1, -1),
        "large": (rng.standard_normal((6, 9)) * 1e30).astype(np.float32),
    }
    return cases


FORMATS = [(2, 8), (4, 8), (8, 8), (12, 8), (16, 8), (24, 8), (8, 3), (12, 2), (5, 4)]
BLOCKS = [("whole", 16), ("row", 16), ("column", 16), ("tile", 4), ("tile", 16)]


@pytest.mark.parametrize("m, e", FORMATS)
@pytest.mark.parametrize("block, tile", BLOCKS)
@pytest.mark.parametrize("rounding", ["nearest_even", "truncate"])
@pytest.mark.parametrize("operand", ["left", "right"])
def test_quantize_follows_the_semantics_on_random_blocks(m, e, block, tile, rounding, operand):
    rng = np.random.default_rng(m * 100 + e)
    x = (rng.standard_normal((19, 23)) * np.exp(rng.uniform(-6, 6, (19, 23)))).astype(np.float32)
    if e < 8:
        x *= np.float32(2.0 ** (-rng.integers(0, 6)))  # inside and beyond the narrow range
    got = bfp.quantize(x, m, e, rounding, block, tile, operand)
    assert_same_bits(got, reference(x, m, e, rounding, block, tile, operand))


@pytest.mark.parametrize("name, x", list(edge_cases().items()))
@pytest.mark.parametrize("m, e", [(2, 8), (8, 8), (12, 8), (24, 8), (8, 3), (4, 2)])
@pytest.mark.parametrize("rounding", ["nearest_even", "truncate"])
def test_quantize_follows_the_semantics_on_edge_cases(name, x, m, e, rounding):
    for block, tile in [("whole", 16), ("row", 16), ("tile", 3)]:
        got = bfp.quantize(x, m, e, rounding, block, tile)
        assert_same_bits(got, reference(x, m, e, rounding, block, tile))


def test_quantize_equals_the_library_bit_for_bit(tmp_path):
    """Every rounding (stochastic with one seed), block and edge case through the C++ path."""
    rng = np.random.default_rng(11)
    inputs = list(edge_cases().values()) + [
        (rng.standard_normal((33, 40)) * 10).astype(np.float32),
        (rng.standard_normal((1, 300))).astype(np.float32)]
    for x in inputs:
        for m, e in [(2, 8), (12, 8), (24, 8), (6, 3)]:
            for rounding, seed in [("nearest_even", None), ("truncate", None),
                                   ("stochastic", 99)]:
                for block, tile in BLOCKS:
                    for operand in ("left", "right"):
                        got = bfp.quantize(x, m, e, rounding, block, tile, operand, seed)
                        want = cxx_quantize(tmp_path, x, m, e, rounding, block, tile, operand,
                                            seed)
                        assert_same_bits(got, want)


def test_stochastic_rounding_is_unbiased_and_seeded():
    x = np.full((1, 20000), 1.0 + 2.0 ** -14, np.float32)  # between two BFP8 steps of a block
    x[0, 0] = 1.5  # the block's largest sets the exponent
    q = bfp.quantize(x, 8, rounding="stochastic", seed=5)
    assert np.array_equal(bits(q), bits(bfp.quantize(x, 8, rounding="stochastic", seed=5)))
    assert not np.array_equal(q, bfp.quantize(x, 8, rounding="stochastic", seed=6))
    assert set(np.unique(q[0, 1:])) == {np.float32(1.0), np.float32(1.0 + 2.0 ** -7)}
    assert abs(q[0, 1:].mean() - x[0, 1]) < 4 * 2.0 ** -7 / np.sqrt(20000)


def test_encode_gives_the_mantissas_and_exponents():
    x = np.array([[1.5, -0.25, 3.0], [0.0, 6.0, -7.75]], np.float32)
    enc = bfp.encode(x, 8, block="row")
    assert enc["exponents"].tolist() == [[1], [2]]  # floor(log2 3) and floor(log2 7.75)
    assert enc["mantissas"].tolist() == [[96, -16, 192], [0, 192, -248]]
    assert (enc["block_rows"], enc["block_cols"]) == (1, 3)
    scale = 2.0 ** (enc["exponents"] - 8 + 1)
    assert np.array_equal(enc["mantissas"] * scale, bfp.quantize(x, 8, block="row"))
    enc = bfp.encode(np.array([[1.0, np.inf]], np.float32), 8)
    assert enc["non_finite"] == [(0, 1, np.inf)] and enc["mantissas"].tolist() == [[128, 0]]


def test_gemm_is_the_exact_product_rounded_once():
    """Whole blocks: the correctly rounded dot product of the quantized operands (bfp.h, GEMM);
    BFP8 products and these sums are exact in double."""
    rng = np.random.default_rng(3)
    a = rng.standard_normal((17, 64)).astype(np.float32)
    b = rng.standard_normal((64, 9)).astype(np.float32)
    qa, qb = bfp.quantize(a, 8), bfp.quantize(b, 8, operand="right")
    want = (qa.astype(np.float64) @ qb.astype(np.float64)).astype(np.float32)
    assert_same_bits(bfp.gemm(a, b, 8), want)
    assert_same_bits(bfp.gemm(a, b, "fp32"), bfp.gemm(a, b, bfp.FP32))


@pytest.mark.parametrize("m, e, rounding, block, tile, accumulator, seed", [
    (12, 8, "nearest_even", "whole", 16, 0, None),
    (24, 8, "nearest_even", "tile", 16, 0, None),
    (8, 8, "truncate", "row", 16, 0, None),
    (12, 8, "nearest_even", "whole", 16, 20, None),  # a saturating 20-bit accumulator
    (6, 4, "stochastic", "tile", 8, 0, 42),
])
def test_gemm_equals_the_library_bit_for_bit(tmp_path, m, e, rounding, block, tile, accumulator,
                                            seed):
    rng = np.random.default_rng(m)
    a = (rng.standard_normal((21, 40)) * 3).astype(np.float32)
    b = rng.standard_normal((40, 13)).astype(np.float32)
    a[0, 0], b[1, 2], a[3, 5] = np.inf, np.nan, 0.0
    f = bfp.format(m, e, rounding, block, tile)
    got = bfp.gemm(a, b, f, accumulator, seed)
    assert_same_bits(got, cxx_gemm(tmp_path, a, b, m, e, rounding, block, tile, accumulator, seed))


def test_arrays_of_other_types_and_shapes():
    x = np.linspace(-3, 3, 30)  # float64, 1-D: converted to float32, one row
    q = bfp.quantize(x, 6)
    assert q.dtype == np.float32 and q.shape == (30,)
    assert_same_bits(q, reference(x.astype(np.float32), 6)[0])
    f = np.asfortranarray(np.arange(12, dtype=np.float32).reshape(3, 4))
    assert_same_bits(bfp.quantize(f, 4, block="row"),
                     reference(np.ascontiguousarray(f), 4, block="row"))


@pytest.mark.parametrize("call, words", [
    (lambda: bfp.quantize(np.ones(3), 1), "mantissa_bits"),
    (lambda: bfp.quantize(np.ones(3), 12, exponent_bits=9), "exponent_bits"),
    (lambda: bfp.quantize(np.ones(3), 12, rounding="up"), "rounding 'up'"),
    (lambda: bfp.quantize(np.ones(3), 12, block="diagonal"), "block 'diagonal'"),
    (lambda: bfp.quantize(np.ones(3), 12, rounding="stochastic"), "needs a seed"),
    (lambda: bfp.quantize(np.ones((2, 2, 2)), 12), "3-D array"),
    (lambda: bfp.gemm(np.ones((2, 3)), np.ones((2, 3)), 12), "a's columns equal b's rows"),
    (lambda: bfp.gemm(np.ones((2, 3)), np.ones((3, 3)), 12, accumulator_bits=70), "accumulator"),
    (lambda: bfp.gemm(np.ones((2, 3)), np.ones((3, 3)), "bf16"), "not a format"),
])
def test_bad_formats_and_arrays_are_value_errors(call, words):
    with pytest.raises(ValueError, match=words):
        call()


torch = pytest.importorskip("torch")


def test_tensors_in_tensors_out():
    x = torch.randn(8, 12, generator=torch.Generator().manual_seed(0))
    q = bfp.quantize(x, 8, block="tile", tile=4)
    assert isinstance(q, torch.Tensor) and q.dtype == torch.float32
    assert_same_bits(q.numpy(), bfp.quantize(x.numpy(), 8, block="tile", tile=4))
    c = bfp.gemm(x, x.t().contiguous(), 12)
    assert isinstance(c, torch.Tensor)
    assert_same_bits(c.numpy(), bfp.gemm(x.numpy(), x.t().numpy(), 12))


def test_straight_through_gradients():
    x = torch.randn(5, 7, requires_grad=True)
    y = bfp.quantize_ste(x, 6)
    assert_same_bits(y.detach().numpy(), bfp.quantize(x.detach().numpy(), 6))
    (y * torch.arange(35.0).reshape(5, 7)).sum().backward()
    assert torch.equal(x.grad, torch.arange(35.0).reshape(5, 7))
    a = torch.randn(4, 6, requires_grad=True)
    b = torch.randn(6, 3, requires_grad=True)
    g = torch.randn(4, 3)
    bfp.gemm_ste(a, b, 12).backward(g)
    assert torch.allclose(a.grad, g @ b.detach().t()) and torch.allclose(b.grad, a.detach().t() @ g)


def test_a_model_trains_through_the_format():
    """A linear regression whose forward product is BFP8's learns the target to BFP8's error."""
    gen = torch.Generator().manual_seed(1)
    x = torch.randn(256, 16, generator=gen)
    w_true = torch.randn(16, 1, generator=gen)
    y = x @ w_true
    w = torch.zeros(16, 1, requires_grad=True)
    opt = torch.optim.SGD([w], lr=0.1)
    for _ in range(200):
        opt.zero_grad()
        loss = ((bfp.gemm_ste(x, w, 8) - y) ** 2).mean()
        loss.backward()
        opt.step()
    assert loss.item() < 1e-3 * (y ** 2).mean().item()
