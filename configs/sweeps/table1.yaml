# Table I at a reduced budget: number formats (fp32 and BFP with 24..10 mantissa bits, separate
# critics) on the four robots. The paper's protocol is 10 runs of 5000 episodes
# (table1_paper.yaml); this one is 2 seeds of 15k steps with 2.5k random start steps, so that
# both reduced tables (112 runs, table2.yaml shares this file's directory) take about two hours
# on this 2-core machine with --jobs 2: measured at 30k steps, Hopper's 14 Table I runs took
# 33 min, and the BFP variants' exact GEMMs make them up to 3x slower than fp32. Runs use the
# golden agent (run.model: functional): the SystemC model learns the same, bit for bit.
#   td3sim sweep configs/sweeps/table1.yaml --jobs 2
name: table1
envs: [hopper, half_cheetah, walker2d, ant]
variants: [td3_ori, bfp24, bfp20, bfp16, bfp12, bfp11, bfp10]
seeds: [0, 1]
steps: 15000
# Both reduced tables write to one directory, so the runs they share (td3_ori, bfp12 with the
# same settings) are trained once and `td3sim report runs/sweeps/reduced` lays out both tables.
out: runs/sweeps/reduced
set:
  td3.start_steps: 2500
  run.model: functional
  run.eval_every: 2500
  run.checkpoint_every: 5000
