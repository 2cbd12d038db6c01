#!/usr/bin/env bash
# Bad-input check of the whole `viso run`: each case damages a copy of one sequence folder in one
# way (a cut or non-numeric IMU row, a NaN, timestamps that go backwards or repeat, a gap, a
# missing, corrupt or wrong-sized image, a truncated or corrupt PCD scan, a bad sensor.yaml, ...)
# and checks the exit status and that the message names the file (and line) of the damage.
#   scripts/bad_inputs.sh [SEQ] [WORKDIR]
# SEQ: a sequence folder to damage (default: a 12 s tank_normal simulated into WORKDIR).
# WORKDIR: where the copies go (default: a fresh temporary folder, removed at the end).
# Prints one line per case and exits 1 if any case crashed or did not report as expected.
set -uo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VISO="${VISO:-$HERE/build/tools/viso}"
[ -x "$VISO" ] || { echo "bad_inputs: $VISO not built (bash scripts/test.sh builds it)" >&2; exit 1; }
WORK="${2:-}"
if [ -z "$WORK" ]; then WORK="$(mktemp -d)"; trap 'rm -rf "$WORK"' EXIT; fi
mkdir -p "$WORK"
SEQ="${1:-}"
if [ -z "$SEQ" ]; then
  SEQ="$WORK/base"
  echo "bad_inputs: simulating a 12 s tank_normal sequence into $SEQ"
  "$VISO" sim --preset tank_normal --duration 12 --seed 5 --out "$SEQ" > "$WORK/sim.log" 2>&1 ||
    { cat "$WORK/sim.log"; exit 1; }
fi
printf 'run: {build_map: false}\n' > "$WORK/nomap.yaml"
failures=0

# nth FILE in a data folder (sorted), relative to mav0.
nth() { echo "$1/data/$(ls "$1/data" | sed -n "${2}p")"; }
# Replace a hard-linked file by its own copy before changing it.
own() { cp --remove-destination "$1" "$1.own" && mv "$1.own" "$1"; }

# case NAME EXPECTED_RC PATTERN COMMAND: COMMAND runs in the copy's mav0 folder; PATTERN is an
# extended regular expression the output must match.
case_() {
  local name=$1 want_rc=$2 pattern=$3 cmd=$4
  local dir="$WORK/c_$name"
  rm -rf "$dir" "$WORK/o_$name"
  cp -al "$SEQ" "$dir"
  if ! (cd "$dir/mav0" && eval "$cmd"); then
    printf '%-12s FAIL  could not damage the copy\n' "$name"
    failures=$((failures + 1))
    return
  fi
  timeout 600 "$VISO" run "$dir" --mode viso --out "$WORK/o_$name" --config "$WORK/nomap.yaml" --quiet --no-plots \
    > "$WORK/log_$name.txt" 2>&1
  local rc=$?
  local line
  line=$(grep -E -m1 -- "$pattern" "$WORK/log_$name.txt" | sed 's/^ *//' | cut -c1-150)
  if [ "$rc" -eq "$want_rc" ] && [ -n "$line" ]; then
    printf '%-12s ok    rc %d  %s\n' "$name" "$rc" "$line"
  else
    printf '%-12s FAIL  rc %d (want %d), no line matching /%s/; log %s\n' "$name" "$rc" "$want_rc" "$pattern" \
      "$WORK/log_$name.txt"
    failures=$((failures + 1))
  fi
  rm -rf "$dir"
}

IMU=imu0/data.csv
case_ intact      0 "accuracy \(" ":"
case_ imu_cut     0 "imu0/data.csv:[0-9]+: expected 7 columns, found 6; IMU row skipped" "own $IMU; head -c -30 $IMU > t && mv t $IMU"
case_ imu_nan     0 "imu0/data.csv:300: non-numeric, NaN or Inf value; IMU row skipped" "own $IMU; sed -i '300s/,[^,]*,/,nan,/' $IMU"
case_ imu_text    0 "imu0/data.csv:500: expected 7 columns, found 2; IMU row skipped" "own $IMU; sed -i '500s/.*/hello,world/' $IMU"
case_ imu_back    0 "imu0/data.csv:401: timestamp [0-9]+ goes backwards; IMU row skipped" "own $IMU; sed -i '400{h;d};401G' $IMU"
case_ imu_repeat  0 "imu0/data.csv:601: timestamp [0-9]+ repeats; IMU row skipped" "own $IMU; sed -i '600p' $IMU"
case_ imu_gap     0 "imu0/data.csv:700: gap of 1.0[0-9]+ s in the IMU data" "own $IMU; sed -i '700,900d' $IMU"
case_ imu_empty   2 "no poses estimated \(never initialised" "own $IMU; head -1 $IMU > t && mv t $IMU"
case_ imu_crlf    0 "accuracy \(" "own $IMU; sed -i 's/\$/\r/' $IMU"
case_ no_imu      1 "imu0/sensor.yaml: missing" "rm -r imu0"
case_ img_missing 0 "cam0/data/[0-9]+.png: image file missing; frame skipped" "rm \$(nth cam0 50)"
case_ img_cut     0 "cam0/data/[0-9]+.png: image unreadable; frame skipped" "f=\$(nth cam0 60); own \$f; head -c 3000 \$f > t && mv t \$f"
case_ img_noise   0 "cam1/data/[0-9]+.png: image unreadable; frame skipped" "f=\$(nth cam1 70); own \$f; head -c 5000 /dev/urandom > \$f"
case_ img_size    0 "cam0/data/[0-9]+.png: image is 376x240 but the calibration says 752x480" \
  "f=\$(nth cam0 80); own \$f; /usr/bin/python3 -c 'import sys, numpy, matplotlib.pyplot as p; p.imsave(sys.argv[1], numpy.zeros((240, 376)), cmap=\"gray\")' \$f"
case_ cam1_row    0 "cam0/data/[0-9]+.png: no cam1 image with the same timestamp; frame skipped" "own cam1/data.csv; sed -i '30d' cam1/data.csv"
case_ cam_back    0 "cam0/data.csv:41: timestamp [0-9]+ goes backwards; row skipped" "own cam0/data.csv; sed -i '40{h;d};41G' cam0/data.csv"
case_ pcd_cut     0 "sonar0/data/[0-9]+.pcd: truncated binary data: POINTS [0-9]+ x 16 bytes, but only [0-9]+ bytes left; scan skipped" \
  "f=\$(nth sonar0 10); own \$f; head -c 20000 \$f > t && mv t \$f"
case_ pcd_points  0 "sonar0/data/[0-9]+.pcd: truncated binary data: POINTS 99999999999 " \
  "f=\$(nth sonar0 11); own \$f; sed -i '0,/POINTS/s/POINTS [0-9]*/POINTS 99999999999/; 0,/WIDTH/s/WIDTH [0-9]*/WIDTH 99999999999/' \$f"
case_ pcd_width   0 "sonar0/data/[0-9]+.pcd:11: PCD header WIDTH x HEIGHT \([0-9]+ x 1\) disagrees with POINTS 7" \
  "f=\$(nth sonar0 11); own \$f; sed -i '0,/POINTS/s/POINTS [0-9]*/POINTS 7/' \$f"
case_ pcd_missing 0 "sonar0/data/[0-9]+.pcd: cannot open file; scan skipped" "rm \$(nth sonar0 12)"
case_ pcd_noise   0 "sonar0/data/[0-9]+.pcd: PCD header has no DATA line \(truncated\?\); scan skipped" \
  "f=\$(nth sonar0 13); own \$f; head -c 5000 /dev/urandom | tr -d '\n' > \$f"
case_ pcd_nan     0 "sonar0/data/[0-9]+.pcd: 2 non-finite points dropped" \
  "f=\$(nth sonar0 14); own \$f; /usr/bin/python3 -c '
import sys, struct
d = bytearray(open(sys.argv[1], \"rb\").read()); i = d.index(b\"DATA binary\n\") + 12
d[i:i + 4] = struct.pack(\"<f\", float(\"nan\")); d[i + 16:i + 20] = struct.pack(\"<f\", float(\"inf\"))
open(sys.argv[1], \"wb\").write(bytes(d))' \$f"
case_ pcd_empty   0 "sonar0/data/[0-9]+.pcd: PCD header has no DATA line" "f=\$(nth sonar0 15); own \$f; : > \$f"
case_ sonar_back  0 "sonar0/data.csv:21: timestamp [0-9]+ goes backwards; row skipped" "own sonar0/data.csv; sed -i '20{h;d};21G' sonar0/data.csv"
case_ yaml_short  1 "cam0/sensor.yaml: key 'intrinsics': expected 4 values, found 2" "own cam0/sensor.yaml; sed -i 's/intrinsics:.*/intrinsics: [1, 2]/' cam0/sensor.yaml"
case_ yaml_nan    1 "imu0/sensor.yaml: key 'gyroscope_noise_density': not a finite number" \
  "own imu0/sensor.yaml; sed -i 's/gyroscope_noise_density:.*/gyroscope_noise_density: .nan/' imu0/sensor.yaml"
case_ yaml_tbs    1 "cam1/sensor.yaml: key 'T_BS.data': expected 16 values, found 17" "own cam1/sensor.yaml; sed -i 's/data: \[/data: [2.0, /' cam1/sensor.yaml"
case_ gt_row      0 "state_groundtruth_estimate0/data.csv:100: expected 8 or 17 columns, found 3; row skipped" \
  "own state_groundtruth_estimate0/data.csv; sed -i '100s/.*/1,2,3/' state_groundtruth_estimate0/data.csv"

if [ "$failures" -gt 0 ]; then
  echo "bad_inputs: $failures case(s) failed"
  exit 1
fi
echo "bad_inputs: all cases reported as expected"
