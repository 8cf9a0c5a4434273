# Table 1's protocol for machines with more cores: 10 seeds per cell. The paper runs 5000
# episodes each; td3sim budgets steps, so this uses the TD3 paper's 1M steps (episodes end
# early when a robot falls, so 5000 episodes may be fewer or more steps). 25k random start
# steps and evaluations every 5000 steps as in the TD3 paper.
#   td3sim sweep configs/sweeps/table1_paper.yaml --jobs N
name: table1_paper
envs: [hopper, half_cheetah, walker2d, ant]
variants: [td3_ori, bfp24, bfp20, bfp16, bfp12, bfp11, bfp10]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
steps: 1000000
set:
  td3.start_steps: 25000
  run.model: functional
  run.eval_every: 5000
  run.checkpoint_every: 50000
