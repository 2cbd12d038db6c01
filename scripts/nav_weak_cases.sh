#!/usr/bin/env bash
# SIO's weak cases with and without the depth sensor and the DVL, and dead reckoning (issue 38):
# a 60 x 20 deg sonar, a sonar tilted 35 deg down, the wall survey and the never-still wall
# survey, 60 s each over seeds (the camera is not simulated: SIO does not use it, and the other
# sensors' data do not depend on it). Prints one row per sequence: % of distance, se3-aligned for
# SIO, position-yaw aligned for DR.
#   scripts/nav_weak_cases.sh [OUT_DIR] [SEEDS...]       (default /tmp/viso_nav, seeds 3 4)
set -euo pipefail
viso="$(cd "$(dirname "$0")/.." && pwd)/build/tools/viso"
out="${1:-/tmp/viso_nav}"
shift || true
seeds=("$@")
[ "${#seeds[@]}" -gt 0 ] || seeds=(3 4)
mkdir -p "$out"
declare -A cases=(
  [narrow_60x20]="{camera: {enabled: false}, sonar: {fov_horizontal_deg: 60, fov_vertical_deg: 20}}"
  [tilted_35]="{camera: {enabled: false}, sonar: {tilt_down_deg: 35, pan_deg: 0, roll_deg: 0}}"
  [wall_survey]="{camera: {enabled: false}, trajectory: {pattern: wall_survey}}"
  [wall_survey_never_still]="{camera: {enabled: false}, trajectory: {pattern: wall_survey, still_s: 0, ramp_s: 2}}"
)
pct() {  # % of distance of a run's report
  /usr/bin/python3 -c "
import json,sys
j=json.load(open(sys.argv[1]))
a=j.get('accuracy')
print('-' if not a else '%.3f %%' % (a['se3_aligned']['trans_rmse_percent_of_path'] if sys.argv[2]=='se3' else a['trans_rmse_percent_of_path']))" "$1" "$2"
}
echo "| sequence | seed | SIO | SIO + depth + DVL | DR |"
echo "|---|---|---|---|---|"
for name in narrow_60x20 tilted_35 wall_survey wall_survey_never_still; do
  for seed in "${seeds[@]}"; do
    seq="$out/$name-$seed"
    printf '%s\n' "${cases[$name]}" > "$out/$name.yaml"
    [ -d "$seq/mav0" ] || "$viso" sim --preset tank_normal --duration 60 --seed "$seed" --config "$out/$name.yaml" \
      --out "$seq" > /dev/null 2>&1
    row="| $name | $seed"
    for m in "sio" "sio --sensors depth,dvl" "dr"; do
      d="$out/run-$name-$seed-${m// /_}"
      # shellcheck disable=SC2086
      "$viso" run "$seq" --mode $m --out "$d" --no-plots --no-map --quiet > /dev/null 2>&1 || true
      if [ "$m" = "dr" ]; then row="$row | $(pct "$d/report.json" posyaw)"; else row="$row | $(pct "$d/report.json" se3)"; fi
    done
    echo "$row |"
  done
done
