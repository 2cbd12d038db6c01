#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang with ASan and UBSan) and runs each for SECONDS
# (default 30), starting from the corpus in fuzz/corpus/<target> (real packets) and keeping what
# it finds there only in build-fuzz/. Exits non-zero when a target crashes.
#   bash scripts/fuzz.sh [SECONDS] [TARGET ...]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-30}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(fuzz_mavlink fuzz_tlog fuzz_dvl_a50 fuzz_rip fuzz_pcd fuzz_csv fuzz_sensor_yaml fuzz_bag_message)
command -v clang++ > /dev/null || { echo "fuzz: clang++ not found (apt-get install clang)" >&2; exit 1; }
cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build build-fuzz -j"$(nproc 2>/dev/null || echo 2)"
for t in "${TARGETS[@]}"; do
  if [ ! -x "build-fuzz/$t" ]; then
    echo "fuzz: $t was not built (see the cmake output for what it needs)" >&2
    exit 1
  fi
  work="build-fuzz/corpus/${t#fuzz_}"
  mkdir -p "$work"
  [ -d "fuzz/corpus/${t#fuzz_}" ] && cp -n fuzz/corpus/"${t#fuzz_}"/* "$work"/ 2>/dev/null || true
  echo "fuzz: $t for ${SECONDS_EACH} s"
  log="build-fuzz/$t.log"
  rc=0
  "build-fuzz/$t" -max_total_time="$SECONDS_EACH" -print_final_stats=1 -artifact_prefix="build-fuzz/$t-" "$work" > "$log" 2>&1 || rc=$?
  grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::peak_rss_mb|==[0-9]+==ERROR|SUMMARY)" "$log" || true
  if [ "$rc" -ne 0 ]; then
    # The report and the input that crashed, so a CI log alone says what broke.
    grep -v "^#[0-9]" "$log" | grep -E -A3 "(ERROR|what\(\)|SUMMARY|^MS:|Base64)" | head -40 >&2 || true
    echo "fuzz: $t failed (exit $rc); the crash and its input are in $log" >&2
    exit 1
  fi
done
