#!/usr/bin/env bash
# Copies the small outputs of a sweep's finished runs (summary.json, eval.csv, metrics.csv,
# config.yaml; never checkpoints) into a directory of the same layout, to be committed:
#   tools/collect_results.sh runs/sweeps/pilot docs/results/pilot
# A run counts as finished when its summary.json reached the run's budget (run.steps, or
# run.episodes when set); runs still training or stopped early are left out, so this is safe to
# call while the sweep goes on.
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: collect_results.sh SWEEP_OUT DEST" >&2
  exit 2
fi
src=$1 dest=$2
[ -d "$src" ] || { echo "collect_results.sh: no such sweep directory: $src" >&2; exit 2; }
python3 - "$src" "$dest" <<'PY'
import json, pathlib, shutil, sys
src, dest = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
copied = 0
for summary in sorted(src.glob("*/*/seed*/summary.json")):
    run = summary.parent
    s = json.loads(summary.read_text())
    steps = episodes = 0
    section = ""
    for line in (run / "config.yaml").read_text().splitlines():
        key, _, value = line.strip().partition(":")
        if not line.startswith(" "):
            section = key
        elif section == "run" and line.startswith("  ") and not line.startswith("   "):
            if key == "steps": steps = int(value)
            if key == "episodes": episodes = int(value)
    if s["steps"] < steps and not (episodes > 0 and s["episodes"] >= episodes):
        continue
    out = dest / run.relative_to(src)
    out.mkdir(parents=True, exist_ok=True)
    for name in ("summary.json", "eval.csv", "metrics.csv", "config.yaml"):
        if (run / name).exists():
            shutil.copyfile(run / name, out / name)
    copied += 1
print(f"collect_results: {copied} finished runs copied to {dest}")
PY
