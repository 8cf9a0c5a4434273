"""td3sim.gemm_cycles: the array's closed-form cycles, as `td3sim gemm` prints them and as the
clocked PE model counts them."""

import re

import numpy as np
import pytest

import td3sim
from conftest import cli

SHAPES = [
    dict(rows=16, cols=16, m=256, k=256, n=256),
    dict(rows=8, cols=4, m=1, k=17, n=9),
    dict(rows=16, cols=16, m=11, k=64, n=300, add_latency=5, mul_latency=4),
    dict(rows=16, cols=16, m=64, k=40, n=50, double_buffer=True, pipelined_folds=True),
    dict(rows=32, cols=32, m=256, k=300, n=400, count=8, split="output"),
    dict(rows=16, cols=8, m=100, k=100, n=100, count=4, split="tiles", double_buffer=True),
]


def gemm_flags(shape):
    flags = []
    for key, value in shape.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            flags.append(flag)
        else:
            flags += [flag, str(value)]
    return flags


@pytest.mark.parametrize("shape", SHAPES)
def test_cycles_are_what_the_command_prints(shape):
    printed = cli("gemm", *gemm_flags(shape)).stdout
    cycles = int(re.search(r"^cycles (\d+)", printed, re.M).group(1))
    assert td3sim.gemm_cycles(**shape) == cycles


@pytest.mark.parametrize("shape", [s for s in SHAPES if s.get("count", 1) == 1])
def test_cycles_are_what_the_clocked_pe_model_counts(shape):
    rng = np.random.default_rng(0)
    a = rng.integers(-2047, 2048, (shape["m"], shape["k"]), dtype=np.int32)
    b = rng.integers(-2047, 2048, (shape["k"], shape["n"]), dtype=np.int32)
    pe = {k: v for k, v in shape.items() if k not in ("m", "k", "n")}
    cycles, sums = td3sim.pe_level_gemm(a, b, **pe)
    assert cycles == td3sim.gemm_cycles(**shape)
    assert np.array_equal(sums, a.astype(np.int64) @ b.astype(np.int64))


def test_one_fold_by_its_closed_form():
    """One R x C tile streaming M rows: M + La*R + C - 2 + Lm cycles (docs/accelerator.md),
    plus the R cycles that load the tile's weights."""
    for la, lm in [(1, 0), (5, 4)]:
        streamed = td3sim.gemm_cycles(16, 16, 40, 16, 16, add_latency=la, mul_latency=lm)
        assert streamed == 16 + 40 + la * 16 + 16 - 2 + lm


def test_bad_shapes_raise_config_error():
    with pytest.raises(td3sim.ConfigError, match="rows 0: out of range"):
        td3sim.gemm_cycles(0, 16, 1, 1, 1)
    with pytest.raises(td3sim.ConfigError, match="split 'diagonal'"):
        td3sim.gemm_cycles(16, 16, 1, 1, 1, split="diagonal")
    with pytest.raises(td3sim.ConfigError, match="pipelined_folds: needs double_buffer"):
        td3sim.gemm_cycles(16, 16, 1, 1, 1, pipelined_folds=True)
