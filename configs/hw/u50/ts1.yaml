# TS1 on the calibrated U50 (fp32 PEs, TS1 critics): pair with --variant ts1.
# FITTED (docs/calibration.md): fp32 PEs without shadow weight registers.
include: base.yaml
array: {double_buffer: false}
