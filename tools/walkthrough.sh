#!/usr/bin/env bash
# The new user's walkthrough: every command README.md and docs/ show, run from the repository
# root as a user would after `bash tools/test.sh`, in the pages' order. A command the page says
# runs for hours runs shortened (its line says how: fewer steps, one shard); a GUI runs with no
# display only to open its file. Writes LOG (Markdown: each command, its exit status, its time and
# the last lines it printed) and prints one line a command. Outputs go where the pages say
# (runs/, reports/, /tmp/nb), all of them ignored by git; the runs it makes are removed first.
#   bash tools/walkthrough.sh [LOG]            # default: reports/walkthrough.md
set -uo pipefail
cd "$(dirname "$0")/.."
log="${1:-reports/walkthrough.md}"
mkdir -p "$(dirname "$log")"
td3=build/release/src/cli/td3sim
[[ -x $td3 ]] || { echo "walkthrough: $td3 is missing; build first (bash tools/test.sh)" >&2; exit 2; }
rm -rf runs/cheetah runs/pendulum runs/traced runs/cheetah_sine runs/run_hopper_seed0 \
  runs/rollout_ant_seed3 \
  runs/sweeps/reduced reports/stats reports/dse /tmp/nb /tmp/dse /tmp/td3sim_prefix
failed=0
{
  echo "# Walkthrough: every command of README.md and docs/"
  echo
  echo "$(date -u +%Y-%m-%dT%H:%MZ), $(git rev-parse --short HEAD), $(nproc) cores."
} > "$log"

# step PAGE NOTE COMMAND: runs COMMAND (bash), logs it under PAGE with NOTE (how it differs from
# the page's, or "as shown").
step() {
  local page="$1" note="$2" cmd="$3" start out rc
  start=$(date +%s.%N)
  out=$(bash -c "$cmd" 2>&1)
  rc=$?
  local secs
  secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  [[ $rc -eq 0 ]] || failed=$((failed + 1))
  local warnings
  warnings=$(printf '%s\n' "$out" | grep -c '\[warning\]')
  printf '%-22s rc %d %7ss %2d warnings  %s\n' "$page" "$rc" "$secs" "$warnings" "$cmd"
  {
    echo
    echo "## \`$cmd\`"
    echo
    echo "$page; $note. Exit $rc in $secs s, $warnings warning(s). Its last lines:"
    echo
    echo '```'
    printf '%s\n' "$out" | tr '\r' '\n' | grep -v '^$' | tail -n 6
    echo '```'
  } >> "$log"
}

r=README.md
step $r "as shown" "$td3 --help"
step $r "--steps 3000 for 100000 (hours here); it warns that no training happens before td3.start_steps" \
  "$td3 run --env half_cheetah --variant td3_ori --steps 3000 --seed 1 --out runs/cheetah"
step $r "--steps 4000 for 200000" "$td3 run --resume runs/cheetah --steps 4000"
step $r "as shown (minutes)" "$td3 run --config configs/runs/inverted_pendulum.yaml --out runs/pendulum"
step $r "as shown" "$td3 config --variant bfp12_ts1 --set td3.batch_size=128"
step $r "as shown" "$td3 estimate --env hopper -n 100"
step $r "as shown" "$td3 estimate --env ant --variant td3_ori --set hw.array.count=3 --json | tail -n 3"
step $r "as shown" "$td3 estimate --env hopper --hw u50/td3lite --variant bfp12_ts1"
step $r "as shown" "$td3 estimate --env ant --timing-only"
step $r "as shown" "$td3 estimate --env hopper --stats reports/stats && ls reports/stats"
step $r "as shown" "$td3 estimate --env ant --timing-only --engine plain"
step $r "as shown" "$td3 gemm --rows 16 --cols 16 --m 256 --k 256 --n 256 --pe-level"
step $r "as shown" "$td3 run --env hopper --steps 1200 --set td3.start_steps=1000 \
  --set trace.enabled=true --set trace.first_iteration=1100 --set trace.iterations=3 \
  --out runs/traced && ls runs/traced"
step $r "with no display: the save file opens and names the VCD's signals" \
  "grep -c 'SystemC\\.' runs/traced/trace.gtkw && head -n 3 runs/traced/trace.gtkw"
step $r "as shown" "$td3 envs"
step $r "as shown" "$td3 rollout --env ant --policy random --episodes 5 --seed 3"
step $r "as shown" "$td3 rollout --env half_cheetah --policy sine --reset-noise 0 \
  --set env.max_episode_steps=200 --out runs/cheetah_sine"
step $r "one shard of the 112 runs (--shard 1/112; the whole sweep takes hours at two jobs)" \
  "$td3 sweep configs/sweeps/table1.yaml --jobs 2 --shard 1/112"
step $r "over the one run the shard made" "$td3 report runs/sweeps/reduced --out reports"
step $r "as shown" "$td3 report --out reports"
step $r "as shown" "/usr/bin/python3 tools/plot_learning.py runs/sweeps/reduced --out reports"
step $r "as shown" "$td3 dse configs/dse/question.yaml"
step $r "as shown" "/usr/bin/python3 tools/plot_dse.py reports/dse/question"
step $r "as shown" "$td3 dse configs/dse/codesign.yaml && /usr/bin/python3 tools/plot_codesign.py reports/dse/codesign"
step $r "as shown" "$td3 report --out reports && /usr/bin/python3 tools/plot_hardware.py reports"
step $r "as shown" "PYTHONPATH=build/release/python /usr/bin/python3 python/examples/notebook.py --out /tmp/nb"

a=docs/accelerator.md
step $a "as shown" "$td3 estimate --env hopper -n 100 --fill 1000"
step $a "as shown" "$td3 estimate --variant td3_ori --set hw.array.count=3 --set hw.wuu.lanes=16"
step $a "as shown" "$td3 estimate --env ant --hw u50/td3lite --variant bfp12_ts1 --timing-only"
step $a "as shown" "$td3 estimate --env hopper -n 8 --stats reports/stats"
step $a "as shown" "$td3 run --env hopper --steps 2000 --set td3.start_steps=1000 \
  --set trace.enabled=true --set trace.first_iteration=1500 --set trace.iterations=3 && \
  ls runs/run_hopper_seed0"

c=docs/calibration.md
step $c "as shown (the full fit, --jobs 2 --in-place, ran apart: 8 min)" \
  "$td3 calibrate configs/calibration/u50.yaml --check"

d=docs/dse.md
step $d "as shown" "$td3 dse configs/dse/seven.yaml --jobs 2"
step $d "as shown" "$td3 dse configs/dse/seven_nsga2.yaml"
step $d "as shown" "$td3 dse configs/dse/array.yaml --env walker2d --set hw.clock_mhz=200 --out /tmp/dse"

k=docs/cluster.md
step $k "--status of the shard's sweep (the Slurm submission is ctest's Cluster test)" \
  "$td3 sweep configs/sweeps/table1.yaml --status | head -n 3"
step $k "as shown" "/usr/bin/python3 tools/cluster_cost.py docs/results/cluster/rates.csv \
  configs/sweeps/table1_paper.yaml configs/sweeps/table2_paper.yaml --lengths docs/results/pilot"

p=docs/python.md
step $p "as shown" "PYTHONPATH=build/release/python /usr/bin/python3 -c \"import td3sim; print(td3sim.config()['hw']['clock_mhz'])\""
step $p "into /tmp/td3sim_prefix, not /usr/local" \
  "cmake --install build/release --prefix /tmp/td3sim_prefix > /dev/null && cd /tmp && \
  PYTHONPATH=/tmp/td3sim_prefix/lib/python3.11/dist-packages /usr/bin/python3 -c \
  \"import td3sim; print(td3sim.__file__)\""

echo "walkthrough: $failed command(s) failed; log in $log"
[[ $failed -eq 0 ]]
