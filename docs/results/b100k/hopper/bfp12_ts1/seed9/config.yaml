# td3sim effective config: every key, fully resolved
seed: 9
out_dir: "/work/main/runs/sweeps/b100k/hopper/bfp12_ts1/seed9"
env:
  name: "hopper"
  model: "hopper.xml"
  max_episode_steps: 1000
  reset_noise_scale: 0.005
  terminate_when_unhealthy: true
  host_step_us: 63
hw:
  clock_mhz: 160
  array:
    rows: 16
    cols: 16
    double_buffer: true
    pipelined_folds: true
    count: 16
    split: tiles
    multiplier_budget: 1120000
    fp32_adder_area: 518
    dsp_share: 0.495313
    broadcast: true
  converter:
    elements_per_cycle: 104
    latency: 4
  weight_buffer:
    capacity_kib: 0
    word_bits: 32
    stored_as: word
    memory: uram
    ports: 104
    latency: 2
  intermediate_buffer:
    capacity_kib: 0
    word_bits: 32
    stored_as: pe_format
    memory: bram
    ports: 104
    latency: 2
  gradient_buffer:
    capacity_kib: 0
    word_bits: 32
    stored_as: word
    memory: uram
    ports: 64
    latency: 2
  hbm:
    channels: 32
    bytes_per_cycle: 32
    latency: 64
    capacity_gib: 8
  loss_unit:
    multipliers: 1
    adders: 1
    special_units: 1
    lanes: 16
    latency: 12
  wuu:
    multipliers: 2
    adders: 1
    special_units: 1
    lanes: 53
    latency: 12
  noise:
    words_per_cycle: 16
    words_per_index: 2
    words_per_normal: 12
  pcie:
    generation: 3
    lanes: 16
    efficiency: 0.85
    latency_ns: 1000
  host:
    step_time: "config"
  quantum_cycles: 100000
  flow: overlapped
  weight_update: layerwise
  resources:
    dsp_a_bits: 27
    dsp_b_bits: 18
    fp32_multiplier:
      ff: 143
      lut: 78
      bram36: 0
      dsp: 3
      uram: 0
    fp32_adder:
      ff: 243
      lut: 338
      bram36: 0
      dsp: 0
      uram: 0
    fp32_special:
      ff: 400
      lut: 500
      bram36: 0
      dsp: 0
      uram: 0
    pe_ff_per_bit: 1
    pe_ff_base: 2
    pe_lut_per_bit: 1
    pe_lut_base: 2
    fp32_pe_ff: 64
    fabric_multiplier_lut_per_bit2: 0.6
    fabric_multiplier_ff_per_bit2: 0
    converter_ff_per_lane: 70
    converter_lut_per_lane: 120
    noise_ff_per_word: 20
    noise_lut_per_word: 10
    controller_ff: 6000
    controller_lut: 9000
    shell:
      ff: 120000
      lut: 140680
      bram36: 216
      dsp: 4
      uram: 0
  energy:
    static_w: 20.1149
    fp32_mac_pj: 46
    bfp_mac_pj_per_bit2: 0.031
    bfp_mac_pj_base: 1
    fp32_multiply_pj: 37
    fp32_add_pj: 9
    fp32_special_pj: 100
    conversion_pj: 1
    bram_read_pj_per_byte: 1.25
    bram_write_pj_per_byte: 1.5
    hbm_pj_per_byte: 31
    pcie_pj_per_byte: 60
    lfsr_word_pj: 0.2
  device:
    name: "Alveo U50"
    capacity:
      ff: 1743360
      lut: 871680
      bram36: 1344
      dsp: 5952
      uram: 640
td3:
  hidden: [256, 256]
  critic:
    topology: ts
    shared_layers: 1
    shared_width: 300
    subset: 256
  optimizer:
    kind: rmsprop
    lr: 3e-04
    alpha: 0.99
    beta1: 0.9
    beta2: 0.999
    eps: 1e-08
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  target_update: soft
  policy_delay: 2
  start_steps: 25000
  exploration_noise: 0.1
  policy_noise: 0.2
  noise_clip: 0.5
  replay_capacity: 1000000
  rng: lfsr16
  numerics:
    forward:
      kind: bfp
      mantissa_bits: 12
      exponent_bits: 8
      rounding: nearest_even
      block: whole
      tile: 16
    backward:
      kind: bfp
      mantissa_bits: 12
      exponent_bits: 8
      rounding: nearest_even
      block: whole
      tile: 16
    gradient:
      kind: bfp
      mantissa_bits: 12
      exponent_bits: 8
      rounding: nearest_even
      block: whole
      tile: 16
    accumulator_bits: 0
  threads: 1
run:
  model: "functional"
  steps: 100000
  episodes: 0
  eval_every: 5000
  eval_episodes: 10
  checkpoint_every: 25000
  progress_seconds: 1
  cycles_every: 1
rollout:
  policy: "random"
  episodes: 3
trace:
  enabled: false
  first_iteration: 0
  iterations: 10
  path: ""
