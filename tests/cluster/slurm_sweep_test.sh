#!/usr/bin/env bash
# The Slurm backend against a real one-node Slurm (CI; a few minutes at most):
#   tests/cluster/slurm_sweep_test.sh [TD3SIM]     TD3SIM: default build/release/src/cli/td3sim
# Installs Slurm's Debian packages if missing, starts munged, slurmctld and slurmd on 127.0.0.1
# under a private directory (tools/slurm_local.sh), submits a sweep of 8 short runs through
# `td3sim sweep --backend slurm` (2 runs per array task), requeues one task while its first run
# is part way (`scontrol requeue`), and checks that
#   - the requeued task ran twice and its run resumed from the checkpoint the requeue left,
#   - `td3sim sweep --status` saw the sweep through Slurm, and says every run is done at the end,
#   - every run is byte for byte the run of the same sweep run locally (all but the wall-clock
#     fields of summary.json, the lock's pid and config.yaml's out_dir),
# then stops every daemon by the PID it wrote. Prints the test's wall time.
set -euo pipefail
cd "$(dirname "$0")/../.."
start=$SECONDS
td3sim=$(realpath "${1:-build/release/src/cli/td3sim}")
[ -x "$td3sim" ] || { echo "slurm_sweep_test: no td3sim binary at $td3sim" >&2; exit 2; }

bash tools/slurm_local.sh install
base=$(mktemp -d /tmp/td3sim-slurm-test.XXXXXX)
chmod 0755 "$base"
cleanup() {
  bash tools/slurm_local.sh stop "$base/cluster" || true
  [ -n "${KEEP:-}" ] || rm -rf "$base"
}
trap cleanup EXIT
eval "$(bash tools/slurm_local.sh start "$base/cluster")"
echo "slurm_sweep_test: Slurm up after $((SECONDS - start)) s (SLURM_CONF=$SLURM_CONF)"

fail() {
  echo "slurm_sweep_test: FAILED: $*" >&2
  exit 1
}

# Runs long enough (about 5 s each) that a requeue lands part way through one.
cat >"$base/tiny.yaml" <<EOF
name: tiny
envs: [hopper]
variants: [td3_ori, bfp12]
seeds: [0, 1, 2, 3]
steps: 12000
out: $base/slurm_runs
set:
  run.model: functional
  td3.hidden: [64, 64]
  td3.batch_size: 64
  td3.start_steps: 100
  run.eval_every: 3000
  run.eval_episodes: 1
  run.progress_seconds: 0.25
EOF

"$td3sim" --log-level warn sweep "$base/tiny.yaml" --backend slurm --runs-per-task 2 \
  --signal-lead 10 --time 10:00 | tee "$base/submitted.txt"
job=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["job_id"])' \
  "$base/slurm_runs/slurm/submission-1.json")
first=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["tasks"][0][0])' \
  "$base/slurm_runs/slurm/manifest-1.json")
first_log="$base/slurm_runs/logs/$(echo "$first" | tr / _).log"

# The local sweep of the same file, while the array job runs.
"$td3sim" --log-level warn sweep "$base/tiny.yaml" --out "$base/local_runs" --jobs 1 \
  >"$base/local.txt" 2>&1 &
local_pid=$!

# Requeue task 0 once its first run has made progress (1000 to 10999 of its 12000 steps).
deadline=$((SECONDS + 60))
until grep -qE '^step ([1-9][0-9]{3}|10[0-9]{3})/12000 ' "$first_log" 2>/dev/null; do
  [ $SECONDS -lt $deadline ] || fail "task ${job}_0 did not start its first run ($first_log)"
  sleep 0.2
done
status=$("$td3sim" --log-level warn sweep "$base/tiny.yaml" --status)
echo "$status" | grep -qE "running  $first  \(slurm ${job}_0 RUNNING\)  step [0-9]+/12000" ||
  fail "--status did not show $first running in task ${job}_0: $status"
timeout 5 scontrol requeue "${job}_0"
echo "slurm_sweep_test: requeued ${job}_0 at $(grep -oE '^step [0-9]+' "$first_log" | tail -1)"

deadline=$((SECONDS + 150))
while [ -n "$(timeout 5 squeue -h -j "$job" -o %i 2>/dev/null)" ]; do
  [ $SECONDS -lt $deadline ] || fail "job $job still queued after 150 s: $(timeout 5 squeue -j "$job")"
  sleep 0.5
done
wait "$local_pid" || fail "the local sweep failed: $(tail -3 "$base/local.txt")"
echo "slurm_sweep_test: array job $job and the local sweep done after $((SECONDS - start)) s"

task_log="$base/slurm_runs/slurm/logs/${job}_0.out"
grep -q "array task ${job}_0, restart 1" "$task_log" ||
  fail "task ${job}_0 was not started again after the requeue: $(cat "$task_log")"
grep -q "stopped; checkpoint in" "$first_log" ||
  fail "$first was not stopped with a checkpoint by the requeue: $(tail -3 "$first_log")"
final=$("$td3sim" --log-level warn sweep "$base/tiny.yaml" --status)
echo "$final" | grep -q "8 runs: 8 done" || fail "--status at the end: $final"

python3 - "$base/local_runs" "$base/slurm_runs" <<'PY' || fail "runs differ from the local sweep"
import json, pathlib, sys
local, slurm = map(pathlib.Path, sys.argv[1:])
compared = 0
runs = sorted(p.parent for p in local.glob("hopper/*/seed*/summary.json"))
assert len(runs) == 8, f"{len(runs)} local runs"
for run in runs:
    other = slurm / run.relative_to(local)
    files = sorted(p.relative_to(run) for p in run.rglob("*") if p.is_file() and p.name != ".lock")
    assert files == sorted(p.relative_to(other) for p in other.rglob("*")
                           if p.is_file() and p.name != ".lock"), f"{run}: other files"
    for f in files:
        a, b = (run / f).read_bytes(), (other / f).read_bytes()
        if f.name == "summary.json":
            drop = lambda s: {k: v for k, v in json.loads(s).items() if not k.endswith("_this_session")}
            a, b = drop(a), drop(b)
        elif f.name == "config.yaml":
            drop = lambda s: [l for l in s.splitlines() if not l.startswith(b"out_dir:")]
            a, b = drop(a), drop(b)
        assert a == b, f"{run.relative_to(local)}/{f} differs"
        compared += 1
print(f"slurm_sweep_test: {compared} files of 8 runs equal to the local sweep's")
PY
echo "slurm_sweep_test: passed in $((SECONDS - start)) s"
