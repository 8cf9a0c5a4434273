#!/usr/bin/env bash
# Sets up, builds and runs td3sim's main job on its default config (configs/default.yaml):
# TD3lite (BFP12-TS1) trained on Hopper, in runs/run_hopper_seed0. Ctrl-C checkpoints; run this
# script again to continue where it stopped. Extra arguments go to `td3sim run`, e.g.
#   bash tools/run.sh --steps 100000 --env half_cheetah
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset release
cmake --build --preset release --target td3sim
td3sim=build/release/src/cli/td3sim
if [ $# -eq 0 ] && [ -f runs/run_hopper_seed0/checkpoint/manifest.json ]; then
  exec "$td3sim" run --resume runs/run_hopper_seed0
fi
exec "$td3sim" run --config configs/default.yaml "$@"
