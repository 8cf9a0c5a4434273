#!/usr/bin/env bash
# The SystemC model's cost over the golden agent: wall-clock seconds per full iteration of
#   td3sim run --model functional   and   td3sim run --model systemc
# on the same config (default: the paper's, Hopper, TD3lite = bfp12_ts1, batch 256), with tracing
# off, evaluations and checkpoints out of the way. Target: systemc / functional <= 1.05 (issue 26).
# Also times `td3sim estimate -n 100` on the paper's config (target: seconds).
# Builds nothing: expects build/release/src/cli/td3sim (cmake --build --preset release).
#   bench/compare_models.sh               # ROUNDS=3 STEPS=1500 START=500 ENV=hopper VARIANT=bfp12_ts1
# Each model runs ROUNDS times, interleaved; the best time of each is kept.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
td3sim="$root/build/release/src/cli/td3sim"
rounds="${ROUNDS:-3}"
steps="${STEPS:-1500}"
start="${START:-500}"
env_name="${ENV:-hopper}"
variant="${VARIANT:-bfp12_ts1}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
[ -x "$td3sim" ] || { echo "compare_models: build $td3sim first" >&2; exit 2; }

seconds() {  # wall seconds of one command
  local t0 t1
  t0=$(date +%s.%N)
  "$@" >/dev/null 2>&1
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }'
}
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (a < b ? a : b) }'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { print a / b }'; }

best_functional=999999 best_systemc=999999
for round in $(seq "$rounds"); do
  for model in functional systemc; do
    s=$(seconds "$td3sim" --log-level warn run --env "$env_name" --variant "$variant" \
      --model "$model" --steps "$steps" --out "$work/$model$round" \
      --set td3.start_steps="$start" --set run.eval_every="$steps" --set run.eval_episodes=1 \
      --set run.checkpoint_every=0 --set run.progress_seconds=1000)
    if [ "$model" = functional ]; then
      best_functional=$(min "$s" "$best_functional")
    else
      best_systemc=$(min "$s" "$best_systemc")
    fi
  done
done
cmp -s "$work/functional1/metrics.csv" "$work/systemc1/metrics.csv" ||
  { echo "compare_models: the two models learned differently" >&2; exit 1; }
iterations=$steps
printf "%s %s, %d steps (%d training iterations), best of %d:\n" "$env_name" "$variant" \
  "$steps" "$((steps - start))" "$rounds"
printf "  functional  %8.3f s  %8.3f ms per step\n" "$best_functional" \
  "$(ratio "$best_functional" "$iterations" | awk '{ print $1 * 1000 }')"
printf "  systemc     %8.3f s  %8.3f ms per step\n" "$best_systemc" \
  "$(ratio "$best_systemc" "$iterations" | awk '{ print $1 * 1000 }')"
printf "  systemc / functional = %.3f   (target <= 1.05)\n" \
  "$(ratio "$best_systemc" "$best_functional")"
e=$(seconds "$td3sim" estimate --env "$env_name" --variant "$variant" -n 100)
printf "td3sim estimate -n 100 (%s %s): %.2f s\n" "$env_name" "$variant" "$e"
