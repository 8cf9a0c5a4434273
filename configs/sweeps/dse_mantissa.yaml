# Design-space exploration: the BFP mantissa width on the calibrated U50 (configs/hw/u50/bfp12,
# whose array count follows the mantissa: a fixed multiplier budget buys more arrays of
# narrower PEs, docs/calibration.md), with TD3lite's topology on Hopper, against the size of
# each array; every point one `td3sim estimate` (FIPS, power, resources).
#   td3sim dse configs/sweeps/dse_mantissa.yaml && /usr/bin/python3 tools/plot_dse.py reports/dse_mantissa.csv
name: dse_mantissa
env: hopper
variant: bfp12_ts1
hw: u50/bfp12
iterations: 8
grid:
  "td3.numerics.forward.mantissa_bits,td3.numerics.backward.mantissa_bits,td3.numerics.gradient.mantissa_bits": [8, 10, 12, 16, 20, 24]
  "hw.array.rows,hw.array.cols": [8, 16, 32]
