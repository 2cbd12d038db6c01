#!/usr/bin/env bash
# Builds VISO-F and runs the demo: simulate a tank sequence, run VISO/VIO/SIO (alone and with depth
# and DVL) and DR, evaluate, map.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
# A fresh build folder skips the tests (faster); an existing one keeps its choice, so running the
# demo in a developer's build does not silently stop `make` from rebuilding the tests.
if [ -f build/CMakeCache.txt ]; then
  cmake -S . -B build > /dev/null
else
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DVISO_BUILD_TESTS=OFF > /dev/null
fi
cmake --build build -j"$jobs" --target viso
build/tools/viso demo "$@"
