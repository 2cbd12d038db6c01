#!/usr/bin/env bash
# Regenerates docs/results.md, the README's results table: for each simulator preset it simulates
# one sequence, runs the estimator on it in each mode (VIO, VISO, and SIO and DR where the preset's
# sonar data differ from tank_normal's), each but DR also with the depth sensor and the DVL, and
# tabulates the translation RMSE in % of distance travelled and the rotation RMSE from each run's
# report.json.
#   bash scripts/results.sh [--duration S] [--seed N] [--out WORKDIR] [--table FILE]
# --duration: seconds simulated per preset (default 60). --seed: the simulator's seed (default 1).
# --out: where the sequences and runs go (default: a temporary folder, removed at the end).
# --table: the file written (default docs/results.md).
# Needs build/tools/viso (bash scripts/test.sh builds it; VISO=PATH, from the repository, overrides).
# Exits 1 if a simulation or a run fails; docs/results.md is only replaced when all succeeded.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

DURATION=60
SEED=1
WORK=""
OUTFILE=docs/results.md
usage() { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION=${2:?--duration needs a value}; shift 2 ;;
    --seed) SEED=${2:?--seed needs a value}; shift 2 ;;
    --out) WORK=${2:?--out needs a value}; shift 2 ;;
    --table) OUTFILE=${2:?--table needs a value}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "results: unknown argument '$1'" >&2; usage >&2; exit 1 ;;
  esac
done
# WORKDIR is taken relative to where the script was called from; everything else to the repository.
if [ -n "$WORK" ]; then mkdir -p "$WORK" && WORK="$(cd "$WORK" && pwd)"; fi
case "$OUTFILE" in /*) ;; *) OUTFILE="$PWD/$OUTFILE" ;; esac
[ "$OUTFILE" != "$PWD/docs/results.md" ] || OUTFILE="$HERE/docs/results.md"
cd "$HERE"

VISO="${VISO:-build/tools/viso}"
PY=/usr/bin/python3
[ -x "$VISO" ] || { echo "results: $VISO not built (bash scripts/test.sh builds it)" >&2; exit 1; }
[ -x "$PY" ] || { echo "results: $PY not found (bash scripts/setup.sh installs it)" >&2; exit 1; }
if [ -z "$WORK" ]; then
  WORK="$(mktemp -d)"
  trap 'rm -rf "$WORK"' EXIT
fi
mkdir -p "$WORK" docs

PRESETS=(tank_normal tank_dark tank_blackout tank_turbid lake)
# tank_dark and tank_blackout change only the water's light and the camera: their sonar, depth
# and DVL data are tank_normal's, so SIO and DR are run on tank_normal, tank_turbid and lake only.
MODES=(vio vio+nav viso viso+nav sio sio+nav dr)
sio_runs() { case "$1" in tank_normal|tank_turbid|lake) return 0 ;; *) return 1 ;; esac; }

NOMAP="$WORK/nomap.yaml"
printf 'run: {build_map: false}\n' > "$NOMAP"
COMMANDS="$WORK/commands.txt"
: > "$COMMANDS"
CELLS="$WORK/cells.tsv"   # preset, mode, translation %, rotation deg
: > "$CELLS"

# run_logged LOG CMD...: runs CMD with its output in LOG, records the command (with the work
# folder written as WORK), and stops the script with the log's tail if the command fails.
run_logged() {
  local log=$1; shift
  local cmd="$*"
  echo "${cmd//"$WORK"/WORK}" >> "$COMMANDS"
  if ! "$@" > "$log" 2>&1; then
    echo "results: failed: $*" >&2
    tail -n 20 "$log" >&2
    exit 1
  fi
}

START=$(date +%s)
for P in "${PRESETS[@]}"; do
  rm -rf "${WORK:?}/$P"
  echo "results: simulating $P ($DURATION s, seed $SEED)"
  run_logged "$WORK/${P}_sim.log" "$VISO" sim --preset "$P" --duration "$DURATION" --seed "$SEED" --out "$WORK/$P"
  for M in "${MODES[@]}"; do
    case "$M" in sio*|dr) sio_runs "$P" || continue ;; esac
    # MODE+nav: the mode with the depth sensor and the DVL.
    ARGS=(--mode "${M%+nav}")
    [ "$M" = "${M%+nav}" ] || ARGS+=(--sensors depth,dvl)
    rm -rf "${WORK:?}/${P}_$M"
    echo "results: running $M on $P"
    run_logged "$WORK/${P}_$M.log" "$VISO" run "$WORK/$P" "${ARGS[@]}" --out "$WORK/${P}_$M" --config "$NOMAP" \
      --quiet --no-plots
    "$PY" - "$WORK/${P}_$M/report.json" "$P" "$M" >> "$CELLS" <<'EOF'
import json, sys
path, preset, mode = sys.argv[1:4]
with open(path) as f:
    acc = json.load(f).get("accuracy")
if not acc:
    sys.exit(f"results: {path} has no accuracy (no ground truth, or too few poses)")
print(f"{preset}\t{mode}\t{acc['trans_rmse_percent_of_path']:.3f}\t{acc['ate']['rotation_deg']['rmse']:.2f}")
EOF
  done
done
ELAPSED=$(( $(date +%s) - START ))

COMMIT=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
if [ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ]; then
  COMMIT="$COMMIT (with uncommitted changes)"
fi
CPU=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo 2>/dev/null | head -n 1)
MACHINE="$(nproc) cores, ${CPU:-unknown CPU}"

TMP="$WORK/results.md"
"$PY" - "$CELLS" "$COMMANDS" "$TMP" "$(date +%F)" "$COMMIT" "$MACHINE" "$DURATION" "$SEED" "$ELAPSED" \
  "${PRESETS[@]}" <<'EOF'
import sys
cells_path, commands_path, out_path, date, commit, machine, duration, seed, elapsed = sys.argv[1:10]
presets = sys.argv[10:]
cells = {}
with open(cells_path) as f:
    for line in f:
        preset, mode, trans, rot = line.rstrip("\n").split("\t")
        cells[(preset, mode)] = f"{trans} % / {rot} deg"
with open(commands_path) as f:
    commands = [line.rstrip("\n") for line in f]

def cell(preset, mode):
    if (preset, mode) in cells:
        return cells[(preset, mode)]
    if mode.startswith("sio") or mode == "dr":
        return "(tank_normal's data)" if preset == "tank_dark" else "(the same)"
    return "-"

rows = ["| mode | " + " | ".join(presets) + " |", "|---|" + "---|" * len(presets)]
names = (("vio", "VIO"), ("vio+nav", "VIO + depth + DVL"), ("viso", "VISO"), ("viso+nav", "VISO + depth + DVL"),
         ("sio", "SIO"), ("sio+nav", "SIO + depth + DVL"), ("dr", "DR"))
for mode, name in names:
    rows.append(f"| {name} | " + " | ".join(cell(p, mode) for p in presets) + " |")

text = f"""# VISO-F results

Generated by `bash scripts/results.sh --duration {duration} --seed {seed}`; do not edit by hand.

- date: {date}
- commit: {commit}
- machine: {machine}
- time: {elapsed} s for all the simulations and runs

Simulated {duration} s sequences, seed {seed}, own initialisation, online calibration on, no map
(`run: {{build_map: false}}`; the map does not change the trajectory). Translation RMSE in % of
distance travelled / rotation RMSE (report.json: `accuracy.trans_rmse_percent_of_path`,
`accuracy.ate.rotation_deg.rmse`). VIO, VISO and DR are aligned in position and yaw (4-DoF, what
they cannot observe), SIO by SE(3). "+ depth + DVL": `--sensors depth,dvl`. DR (`--mode dr`) is
the paper's dead-reckoning baseline: IMU, depth and DVL, no camera, no sonar. tank_dark and
tank_blackout have tank_normal's sonar, depth and DVL data, so SIO and DR run on tank_normal,
tank_turbid and lake only.

""" + "\n".join(rows) + """

## Commands

WORK is the script's work folder; `WORK/nomap.yaml` holds `run: {build_map: false}`.

```
""" + "\n".join(commands) + """
```
"""
with open(out_path, "w") as f:
    f.write(text)
EOF
mv "$TMP" "$OUTFILE"
echo "results: wrote $OUTFILE"
cat "$OUTFILE"
