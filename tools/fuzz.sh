#!/usr/bin/env bash
# A longer fuzz run of the config loader and --set than CI's (tools/fuzz_config.py): N seeded
# mutated inputs (default 10000, about 8 minutes here), failing ones saved for the corpus.
#   tools/fuzz.sh [N] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-10000}" seed="${2:-1}"
cmake --preset release >/dev/null
cmake --build --preset release --target td3sim
exec python3 tools/fuzz_config.py fuzz --runs "$runs" --seed "$seed" \
  --save "runs/fuzz_failures_seed$seed"
