#!/usr/bin/env bash
# Measures each learning variant's training rate, one run at a time on one thread, for the power
# analysis's cost model (tools/power_analysis.py): a 3000-step run with 1000 random start steps
# (2000 training iterations, no evaluation, no checkpoint) per (robot, variant), timed whole.
#   tools/measure_rates.sh build/release/src/cli/td3sim > docs/results/power/rates.csv
set -euo pipefail
td3sim=${1:?usage: measure_rates.sh TD3SIM [ENVS] [VARIANTS]}
envs=${2:-hopper walker2d}
variants=${3:-td3_ori bfp24 bfp12 bfp11 bfp10 ts1 bfp12_ts1 bfp12_ts2 bfp12_hs1_256 bfp12_hs1_300}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "env,variant,seconds_per_1000_iterations"
for env in $envs; do
  for v in $variants; do
    start=$(date +%s.%N)
    "$td3sim" --log-level warn run --env "$env" --variant "$v" --model functional --steps 3000 \
      --set td3.start_steps=1000 --set td3.threads=1 --set run.eval_every=100000 \
      --set run.checkpoint_every=100000 -o "$tmp/run" --force > /dev/null
    end=$(date +%s.%N)
    # The whole run, start-up and random steps included, over its 2000 iterations.
    python3 -c "print('$env,$v,%.2f' % (($end - $start) / 2.0))"
  done
done
