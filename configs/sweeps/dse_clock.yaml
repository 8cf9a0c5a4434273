# Design-space exploration: accelerator clock 100..300 MHz against the array count (TD3lite,
# Hopper). The host step and the PCIe link keep their own times.
#   td3sim dse configs/sweeps/dse_clock.yaml && /usr/bin/python3 tools/plot_dse.py reports/dse_clock.csv
name: dse_clock
env: hopper
variant: bfp12_ts1
iterations: 10
set:
  hw.array.split: output
  hw.array.double_buffer: true
grid:
  hw.clock_mhz: [100, 160, 200, 250, 300]
  hw.array.count: [1, 4, 16]
