#pragma once
// `td3sim dse FILE`: design-space exploration. Every point of a grid of config keys is one
// timing-only estimate through the plain engine, in process (accelerator/engine.h:
// timing_estimate, `td3sim estimate --timing-only --engine plain`), which gives the full SystemC
// model's FIPS, power and resources exactly (tests/cli/engine_test.cc) at thousands of points per
// CPU-second; a point's environment model is loaded once, to refuse a bad one as `estimate`
// does. The points' FIPS, power, FIPS/W and resources go to <out>/<name>.csv, with the points on
// the Pareto front of FIPS against DSPs (no other point has at least the FIPS with at most the
// DSPs, one of the two strictly) marked. tools/plot_dse.py draws it.
//
// File (configs/sweeps/dse_*.yaml):
//   name: dse_mantissa
//   env: hopper              # --env
//   variant: bfp12_ts1       # --variant
//   hw: u50/bfp12            # --hw (default: the run config's accelerator)
//   iterations: 20           # estimate -n
//   set: {KEY: VALUE}        # for every point
//   grid:                    # every combination; "k1,k2" sets several keys to one value
//     hw.array.count: [1, 2, 4]
//   out: reports             # default: reports

#include <string>

#include "config/config.h"

namespace td3sim {

// Runs every point; returns the CSV's path. Throws ConfigError when a point's estimate fails (its
// message names the point).
std::string run_dse(const DseConfig& dse);

}  // namespace td3sim
