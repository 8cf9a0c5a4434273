# bfp24 on the calibrated device: pair with --variant bfp24.
# Written by `td3sim calibrate configs/calibration/u50.yaml` (docs/calibration.md): the base config, the
# design's structural readings and the fitted values. Do not edit; change the calibration file and
# rerun it.
include: base.yaml
flow: overlapped
weight_update: layerwise
array:
  double_buffer: true
  pipelined_folds: true
  broadcast: true
  count: 7
  dsp_share: 0.642968
resources:
  fp32_adder:
    ff: 243
    lut: 338
    bram36: 0
    dsp: 0
  fabric_multiplier_ff_per_bit2: 0
  shell:
    ff: 65300
weight_buffer:
  ports: 146
energy:
  static_w: 20.4175
timing:
  level_ns: 1.73037
  congestion: 6.875
