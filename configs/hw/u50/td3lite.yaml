# TD3lite on the calibrated U50 (13-bit BFP PEs, TS1 critics): pair with --variant bfp12_ts1.
# The same hardware as bfp12.yaml.
include: bfp12.yaml
