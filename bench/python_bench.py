"""The Python module's costs (issue 30), each against the same work in C++ alone, in one run:

  quantize   td3sim.bfp.quantize on a 1M-value float32 array (1000 x 1000), against the C++
             fake_quantize of the same array in a C++ loop (_native.time_quantize): values per
             second, and what the binding adds (the output array, argument checks, GIL).
  estimate   td3sim.estimate(timing_only=True) of the default design on Hopper, against the same
             config load, estimate and JSON text in a C++ loop (_native.time_estimate): the
             Python overhead per call (argument conversion, json.loads, the design checks).

Best of ROUNDS rounds (default 5), each of --repeats calls; run it on a quiet machine.

    PYTHONPATH=build/release/python /usr/bin/python3 bench/python_bench.py
"""

import argparse
import time

import numpy as np

import td3sim
from td3sim import _native, bfp

parser = argparse.ArgumentParser()
parser.add_argument("--rounds", type=int, default=5)
parser.add_argument("--repeats", type=int, default=20)
parser.add_argument("--iterations", type=int, default=20, help="estimate -n")
args = parser.parse_args()


def best(call, repeats):
    """The best over rounds of the mean seconds per call."""
    times = []
    for _ in range(args.rounds):
        start = time.perf_counter()
        for _ in range(repeats):
            call()
        times.append((time.perf_counter() - start) / repeats)
    return min(times)


x = np.random.default_rng(0).standard_normal((1000, 1000), dtype=np.float32)
print(f"quantize, 1M float32 values, best of {args.rounds} rounds of {args.repeats} calls:")
for label, f in (("BFP12 whole", bfp.format(12)), ("BFP8 tile 16", bfp.format(8, block="tile"))):
    fresh = best(lambda: bfp.quantize(x, format=f), args.repeats)
    cxx = min(_native.time_quantize(x, f, args.repeats) for _ in range(args.rounds))
    print(f"  {label}:")
    for name, seconds in (("td3sim.bfp.quantize", fresh), ("C++ alone", cxx)):
        print(f"    {name:19s} {seconds * 1e3:7.3f} ms  {x.size / seconds / 1e6:7.1f} M values/s"
              f"  {seconds / cxx:5.2f} x C++")

repeats = args.repeats * 5
py = best(lambda: td3sim.estimate(timing_only=True, iterations=args.iterations), repeats)
cxx = min(_native.time_estimate(None, "", "", "", [], args.iterations, -1, True, repeats)
          for _ in range(args.rounds))
print(f"estimate --timing-only -n {args.iterations} (Hopper, default design), best of "
      f"{args.rounds} rounds of {repeats} calls:")
print(f"  python {py * 1e6:8.1f} us per call   C++ {cxx * 1e6:8.1f} us per call   "
      f"Python's overhead {(py - cxx) * 1e6:6.1f} us ({100 * (py - cxx) / cxx:4.1f}% of the "
      f"call)")
