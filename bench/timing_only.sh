#!/usr/bin/env bash
# The timing-only mode's speed, in designs per CPU-second: `td3sim estimate --timing-only` (no
# training math, no MuJoCo; the same cycles, FIPS, resources and power as the full model) on every
# shipped design and robot, each estimate one process (SystemC elaborates once per process), the
# same through the plain engine (--engine plain, still one process each: bench/engine_bench times
# it in process, as the DSE runs it), and the full model on the same estimates for comparison.
# CPU time is user + system of the children.
# Builds nothing: expects build/release/src/cli/td3sim (cmake --build --preset release).
#   bench/timing_only.sh        # ROUNDS=3 ITERATIONS=20; the fill is the batch size (256)
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
td3sim="$root/build/release/src/cli/td3sim"
rounds="${ROUNDS:-3}"
iterations="${ITERATIONS:-20}"
[ -x "$td3sim" ] || { echo "timing_only: build $td3sim first" >&2; exit 2; }
designs=("" "--hw literal" "--hw u50/td3_ori --variant td3_ori" "--hw u50/ts1 --variant ts1"
         "--hw u50/bfp24 --variant bfp24" "--hw u50/bfp12 --variant bfp12"
         "--hw u50/td3lite --variant bfp12_ts1")
robots=(hopper half_cheetah walker2d ant)

cpu_seconds() {  # user + system CPU seconds of one sweep over designs × robots with flags "$@"
  local before after self=$BASHPID  # this subshell, which waits for the estimates
  before=$(awk '{ print $14 + $15 + $16 + $17 }' "/proc/$self/stat")
  for d in "${designs[@]}"; do
    for r in "${robots[@]}"; do
      # shellcheck disable=SC2086
      "$td3sim" --log-level error estimate --env "$r" $d -n "$iterations" --json "$@" >/dev/null
    done
  done
  after=$(awk '{ print $14 + $15 + $16 + $17 }' "/proc/$self/stat")
  awk -v a="$before" -v b="$after" -v hz="$(getconf CLK_TCK)" 'BEGIN { print (b - a) / hz }'
}

n=$(( ${#designs[@]} * ${#robots[@]} ))
best_timing=999999 best_full=999999 best_plain=999999
for round in $(seq "$rounds"); do
  t=$(cpu_seconds --timing-only)
  p=$(cpu_seconds --timing-only --engine plain)
  f=$(cpu_seconds --cpu-iterations 0)
  best_timing=$(awk -v a="$t" -v b="$best_timing" 'BEGIN { print (a < b ? a : b) }')
  best_plain=$(awk -v a="$p" -v b="$best_plain" 'BEGIN { print (a < b ? a : b) }')
  best_full=$(awk -v a="$f" -v b="$best_full" 'BEGIN { print (a < b ? a : b) }')
done
printf "%d estimates (%d designs x %d robots, -n %d), best of %d, CPU seconds:\n" "$n" \
  "${#designs[@]}" "${#robots[@]}" "$iterations" "$rounds"
awk -v t="$best_timing" -v p="$best_plain" -v f="$best_full" -v n="$n" 'BEGIN {
  printf "  timing only  %7.2f s  %7.1f designs per CPU-second\n", t, n / t
  printf "  plain engine %7.2f s  %7.1f designs per CPU-second (a process each)\n", p, n / p
  printf "  full model   %7.2f s  %7.1f designs per CPU-second\n", f, n / f
  printf "  full / timing only = %.1f\n", f / t }'
