#!/usr/bin/env bash
# A longer fuzz run of td3sim's inputs than CI's (tools/fuzz_config.py: config files, --set,
# sweep, DSE, calibration and paper files, damaged sweep and results directories): N seeded
# mutated inputs (default 10000, about 12 minutes here), failing ones saved for the corpus.
#   tools/fuzz.sh [N] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-10000}" seed="${2:-1}"
cmake --preset release >/dev/null
cmake --build --preset release --target td3sim
exec python3 tools/fuzz_config.py fuzz --runs "$runs" --seed "$seed" \
  --save "runs/fuzz_failures_seed$seed"
