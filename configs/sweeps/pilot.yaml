# Pilot for choosing Tables I/II's budget by power analysis (issue 15): TD3-ori, 5 seeds, on the
# two robots that learn within this machine's reach, far enough (200k steps) to see the curves
# flatten. From each run's eval.csv the seed spread of the learning performance is read at every
# budget up to 200k. Measured pace: ~400 it/s per core on a quiet machine (Hopper, one thread),
# so 10 runs are about 50 min of wall time at --jobs 2 on a quiet machine (much longer beside
# builds).
#   td3sim sweep configs/sweeps/pilot.yaml --jobs 2
#   tools/collect_results.sh runs/sweeps/pilot docs/results/pilot   # the small files, to commit
name: pilot
envs: [hopper, walker2d]
variants: [td3_ori]
seeds: [0, 1, 2, 3, 4]
steps: 200000
out: runs/sweeps/pilot
set:
  run.model: functional
  run.eval_every: 5000
  run.checkpoint_every: 25000
  td3.threads: 1
