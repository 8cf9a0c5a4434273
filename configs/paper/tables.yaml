# The paper's learning-performance tables (td3lite.txt, Tables I and II): the max over
# evaluations of the mean return, averaged over 10 runs of 5000 episodes. `td3sim report` shows
# them beside td3sim's own runs. Keys are td3sim's variant names (configs/td3/); `columns` also
# lists the paper's own platforms (cpu, gpu), which td3sim has no runs for.
table1:
  title: "Table I: learning performance by number format (separate critics)"
  columns: [gpu, cpu, td3_ori, bfp24, bfp20, bfp16, bfp12, bfp11, bfp10]
  paper:
    hopper:       {gpu: 3416.23, cpu: 3376.46, td3_ori: 3479.66, bfp24: 3211.42, bfp20: 3187.25, bfp16: 2983.64, bfp12: 2818.35, bfp11: 2511.78, bfp10: 1433.81}
    half_cheetah: {gpu: 8451.76, cpu: 8411.87, td3_ori: 8409.1, bfp24: 8172.82, bfp20: 8066.3, bfp16: 6817.67, bfp12: 6604.87, bfp11: 3194.12, bfp10: 2434.88}
    walker2d:     {gpu: 4478.12, cpu: 4510.03, td3_ori: 4452.94, bfp24: 4312.44, bfp20: 4093.21, bfp16: 3771.18, bfp12: 3686.01, bfp11: 2732.36, bfp10: 2331.72}
    ant:          {gpu: 5110.32, cpu: 5033.1, td3_ori: 5117.83, bfp24: 4998.14, bfp20: 4452.67, bfp16: 4112.13, bfp12: 3920.22, bfp11: 3192.75, bfp10: 2432.18}
table2:
  title: "Table II: learning performance by critic sharing (BFP12 unless named)"
  columns: [td3_ori, bfp12, ts1, bfp12_ts1, bfp12_ts2, bfp12_hs1_256, bfp12_hs1_300, bfp12_hs2_256, bfp12_hs2_300]
  paper:
    hopper:       {td3_ori: 3479.66, bfp12: 2818.35, ts1: 3421.63, bfp12_ts1: 3271.72, bfp12_ts2: 2552.76, bfp12_hs1_256: 2387.1, bfp12_hs1_300: 2588.33, bfp12_hs2_256: 2132.44, bfp12_hs2_300: 2127.3}
    half_cheetah: {td3_ori: 8409.1, bfp12: 6604.87, ts1: 8201.82, bfp12_ts1: 7996.51, bfp12_ts2: 6098.8, bfp12_hs1_256: 6551.28, bfp12_hs1_300: 6327.11, bfp12_hs2_256: 5187.56, bfp12_hs2_300: 4968.5}
    walker2d:     {td3_ori: 4452.94, bfp12: 3686.01, ts1: 4348.08, bfp12_ts1: 4126.4, bfp12_ts2: 3211.72, bfp12_hs1_256: 2635.5, bfp12_hs1_300: 2643.97, bfp12_hs2_256: 2011.22, bfp12_hs2_300: 2264.2}
    ant:          {td3_ori: 5117.83, bfp12: 3920.22, ts1: 5003.4, bfp12_ts1: 4874.53, bfp12_ts2: 3287.13, bfp12_hs1_256: 3337.41, bfp12_hs1_300: 3476.54, bfp12_hs2_256: 2412.34, bfp12_hs2_300: 2529.37}
# Tables III and IV: the FPGA designs on the Alveo U50 at 160 MHz (FIPS: full iterations per
# second), and the paper's CPU (Ryzen 7 3800X, PyTorch) and GPU (RTX 2070 Super) baselines.
# Keys are td3sim's calibrated accelerator configs (configs/hw/u50/), each with its variant.
table3:
  title: "Table III: power and energy efficiency"
  columns: [cpu, gpu, td3_ori, ts1, bfp24, bfp12, td3lite]
  variants: {td3_ori: td3_ori, ts1: ts1, bfp24: bfp24, bfp12: bfp12, td3lite: bfp12_ts1}
  paper:
    power_w:    {cpu: 52, gpu: 74, td3_ori: 26, ts1: 25, bfp24: 25, bfp12: 24, td3lite: 24}
    fips:       {cpu: 123, gpu: 320, td3_ori: 550, ts1: 567, bfp24: 1053, bfp12: 2617, td3lite: 2647}
    fips_per_w: {cpu: 2.37, gpu: 4.32, td3_ori: 21.15, ts1: 22.7, bfp24: 42.1, bfp12: 109, td3lite: 110.3}
table4:
  title: "Table IV: resource utilisation on the Alveo U50"
  columns: [td3_ori, ts1, bfp24, bfp12, td3lite]
  variants: {td3_ori: td3_ori, ts1: ts1, bfp24: bfp24, bfp12: bfp12, td3lite: bfp12_ts1}
  paper:
    ff:     {td3_ori: 611000, ts1: 609000, bfp24: 451000, bfp12: 370000, td3lite: 373000}
    lut:    {td3_ori: 763000, ts1: 744000, bfp24: 551000, bfp12: 490000, td3lite: 498000}
    bram36: {td3_ori: 717, ts1: 746, bfp24: 601, bfp12: 512, td3lite: 527}
    dsp:    {td3_ori: 3551, ts1: 3461, bfp24: 2899, bfp12: 2237, td3lite: 2299}
  capacity: {ff: 1743000, lut: 872000, bram36: 1344, dsp: 5952}
