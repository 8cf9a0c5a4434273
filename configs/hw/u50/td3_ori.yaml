# TD3-ori on the calibrated U50 (fp32 PEs, separate critics): pair with --variant td3_ori.
# FITTED (docs/calibration.md): fp32 PEs without shadow weight registers.
include: base.yaml
array: {double_buffer: false}
