#!/usr/bin/env bash
# Installs the Debian 12 packages td3sim needs. Idempotent: packages already present are
# skipped, and `apt-get update` runs once, only when something must be installed.
#   tools/setup.sh            build + run dependencies
#   tools/setup.sh --test     also what the test suite needs (PyTorch cross-check)
#   tools/setup.sh --report   also what reports and plots need (matplotlib)
#   tools/setup.sh --bench    also what bench/compare_torch.sh needs (PyTorch peer, OpenBLAS)
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libsystemc-dev          # SystemC 2.3.4 with TLM-2.0 (pkg-config, C++17)
  libmujoco-dev libqhull-dev  # MuJoCo 2.2.2; its CMake package needs qhull
  libgl-dev libopengl-dev     # ... and the OpenGL development files (find_package(OpenGL))
  libeigen3-dev libspdlog-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libpagmo-dev            # pagmo2 2.18: NSGA-II and hypervolumes for `td3sim dse`
  pybind11-dev python3-dev python3-numpy  # the Python module (python/, docs/python.md)
  clang-format
)
for arg in "$@"; do
  case "$arg" in
    --test) packages+=(python3 python3-numpy python3-torch python3-matplotlib python3-pytest python3-yaml) ;;
    --report) packages+=(python3 python3-numpy python3-matplotlib) ;;
    --bench) packages+=(python3 python3-numpy python3-torch libopenblas0-openmp) ;;
    *) echo "setup.sh: unknown option '$arg' (allowed: --test, --report, --bench)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "setup: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
