include: ../../../../configs/hw/u50/td3lite.yaml
array: {dsp_shar: 0.5}
