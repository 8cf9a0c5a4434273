# Design-space exploration: BFP mantissa width 8..24 against the array count, TD3lite's topology
# on Hopper; every point one `td3sim estimate` (FIPS, power, resources).
#   td3sim dse configs/sweeps/dse_mantissa.yaml && /usr/bin/python3 tools/plot_dse.py reports/dse_mantissa.csv
name: dse_mantissa
env: hopper
variant: bfp12_ts1
iterations: 10
set:
  hw.array.split: output
  hw.array.double_buffer: true
grid:
  "td3.numerics.forward.mantissa_bits,td3.numerics.backward.mantissa_bits,td3.numerics.gradient.mantissa_bits": [8, 10, 12, 16, 20, 24]
  hw.array.count: [1, 4, 16]
