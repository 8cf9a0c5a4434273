#!/usr/bin/env bash
# Writes the values tests/cli/shipped_designs_test.cc holds every shipped design to: each design on
# the four robots, `td3sim estimate -n 6 --cpu-iterations 0 --json` (full model, fill one batch):
# FIPS, cycles per iteration, total resources, total and dynamic power.
#   tools/record_shipped_designs.sh TD3SIM > tests/cli/data/shipped_designs.json
set -euo pipefail
td3sim="${1:?usage: record_shipped_designs.sh TD3SIM}"
designs=("" "--hw literal" "--hw u50/td3_ori --variant td3_ori" "--hw u50/ts1 --variant ts1"
         "--hw u50/bfp24 --variant bfp24" "--hw u50/bfp12 --variant bfp12"
         "--hw u50/td3lite --variant bfp12_ts1")
{
  for d in "${designs[@]}"; do
    for robot in hopper half_cheetah walker2d ant; do
      args="--env $robot${d:+ $d}"
      # shellcheck disable=SC2086
      "$td3sim" --log-level error estimate -n 6 --cpu-iterations 0 --json $args |
        /usr/bin/python3 -c '
import json, sys
r = json.load(sys.stdin)
print(json.dumps({sys.argv[1]: {"fips": r["fips"], "cycles_per_iteration": r["cycles_per_iteration"],
                                "resources": r["resources"]["total"],
                                "power_w": r["power"]["total_w"], "dynamic_w": r["power"]["dynamic_w"]}}))' "$args"
    done
  done
} | /usr/bin/python3 -c '
import json, sys
out = {}
for line in sys.stdin:
    out.update(json.loads(line))
print(json.dumps(out, indent=1, sort_keys=True))'
