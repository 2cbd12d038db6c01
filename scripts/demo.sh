#!/usr/bin/env bash
# Builds VISO-F and runs the demo: simulate a tank sequence, run VISO/VIO/SIO, evaluate, map.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DVISO_BUILD_TESTS=OFF > /dev/null
cmake --build build -j"$jobs" --target viso
build/tools/viso demo "$@"
