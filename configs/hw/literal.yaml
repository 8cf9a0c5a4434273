# The TD3lite accelerator as the paper's text reads literally (Fig. 4, §V-A): one 16×16
# weight-stationary array at 160 MHz, a loss unit with one fp32 multiplier and adder, a WUU with two multipliers
# and an adder, the replay buffer in the U50's HBM, PCIe Gen3 ×16 to the host. Every latency is
# in cycles of the accelerator clock. This literal reading gives far fewer FIPS than the paper's
# Table III (see docs/accelerator.md, "Calibration"). Every key: docs/accelerator.md.
clock_mhz: 160                # accelerator clock
array:                        # systolic_array
  rows: 16                    # R: PEs along the reduction (weight rows)
  cols: 16                    # C: PEs along the outputs (weight columns)
  double_buffer: false        # shadow weight registers (next tile loads while one streams)
  pipelined_folds: false      # with double_buffer: folds follow each other without draining
  count: 1                    # P: arrays working on one GEMM together
  split: batch                # batch: rows of A per array; output: column folds per array;
                              # heads: the two critic heads side by side (count >= 2)
converter:                    # fp_bfp_converter
  elements_per_cycle: 16      # values converted per cycle (0: hw.weight_buffer.ports)
  latency: 4                  # pipeline cycles
weight_buffer:                # bram_buffer: weights, target weights, optimizer state
  capacity_kib: 4096
  word_bits: 32
  ports: 16                   # words per cycle
  latency: 2
intermediate_buffer:          # bram_buffer: batch, activations, deltas
  capacity_kib: 4096
  word_bits: 32
  ports: 16                   # (0: hw.weight_buffer.ports)
  latency: 2
gradient_buffer:              # bram_buffer: weight gradients until the update
  capacity_kib: 1024
  word_bits: 32
  ports: 16
  latency: 2
hbm:                          # hbm_replay_buffer
  channels: 32                # the U50's HBM2 pseudo-channels
  bytes_per_cycle: 32         # per channel (a 256-bit AXI port at the kernel clock)
  latency: 64                 # cycles to the first data
  capacity_gib: 8
loss_unit:                    # fp_unit: the loss (one multiplier, one adder)
  multipliers: 1
  adders: 1
  special_units: 1
  lanes: 1
  latency: 12
wuu:                          # fp_unit: RMSprop and the target update (two multipliers, one adder)
  multipliers: 2
  adders: 1
  special_units: 1            # divide / square root
  lanes: 1                    # (0: hw.weight_buffer.ports / 2)
  latency: 12
noise:                        # lfsr_noise
  words_per_cycle: 16         # LFSR words per cycle
  words_per_index: 2          # a batch index takes two 16-bit words
  words_per_normal: 12        # the Irwin-Hall Gaussian sums 12 words
pcie:                         # pcie_bridge (the U50: Gen3 ×16)
  generation: 3
  lanes: 16
  efficiency: 0.85            # payload share of the line rate (TLP/DLLP overheads)
  latency_ns: 1000            # L0 per transfer (descriptor, doorbell, completion)
host:
  step_time: config           # config: env.host_step_us per step; measured: the live wall time
flow: sequential              # sequential: the paper's Fig. 3; overlapped: host step and PCIe of step t+1 beside training t (docs/accelerator.md)
resources: {include: costs/resources.yaml}  # resource cost table (docs/costs.md)
energy: {include: costs/energy.yaml}        # energy per action (docs/costs.md)
device:                       # the FPGA the design must fit
  name: Alveo U50
  capacity: {ff: 1743360, lut: 871680, bram36: 1344, dsp: 5952, uram: 640}  # URAM288 (docs/costs.md)
