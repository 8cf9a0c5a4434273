# BFP12 on the calibrated U50 (13-bit BFP PEs, separate critics): pair with --variant bfp12.
# FITTED (docs/calibration.md): the share of PEs with DSP48E2 multipliers.
include: base.yaml
array: {dsp_share: 0.2321}
