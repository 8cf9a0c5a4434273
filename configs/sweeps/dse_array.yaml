# Design-space exploration: square array size 8..32 against the array count (TD3lite, Hopper).
#   td3sim dse configs/sweeps/dse_array.yaml && /usr/bin/python3 tools/plot_dse.py reports/dse_array.csv
name: dse_array
env: hopper
variant: bfp12_ts1
iterations: 10
set:
  hw.array.split: output
  hw.array.double_buffer: true
grid:
  "hw.array.rows,hw.array.cols": [8, 16, 32]
  hw.array.count: [1, 2, 4, 8]
