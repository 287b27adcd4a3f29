#!/bin/bash
# The lattice-pebble study behind the collision-sim sections of docs/validation.md and
# docs/performance.md. Usage (from the repository root):
#   cargo build --release -p collision-sim -p contact-model
#   crates/collision-sim/scripts/lattice_study.sh OUTDIR [ROW ...]
#   python3 crates/collision-sim/scripts/study_table.py OUTDIR
# Rows: A1_base A2_dt01 A3_dt0025 A4_n1k A5_loose A6_n8k B_k30_v60 B_k30_v200 B_k30_v2000
#       B_k40_v60 B_k40_v200 B_k40_v600 B_k40_v2000 B_k40_v2000_dt0025 B_k40_v2000_dt01
# (default: all). Each row is one collision in OUTDIR/ROW (summary.json, connections.csv, ...).
set -euo pipefail
B=${COLLISION_SIM:-$(pwd)/target/release/collision-sim}
OUT=$1; shift
mkdir -p "$OUT"; cd "$OUT"
[ -f k30_n1k.json ] || $B test-pebble --radius-r0 16.9 --keep 0.3 --seed 1 --out k30_n1k.json   # N_p = 975
[ -f k30_n2k.json ] || $B test-pebble --radius-r0 21.3 --keep 0.3 --seed 1 --out k30_n2k.json   # N_p = 1912
[ -f k30_n8k.json ] || $B test-pebble --radius-r0 33.8 --keep 0.3 --seed 1 --out k30_n8k.json   # N_p = 8260
[ -f k40_n2k.json ] || $B test-pebble --radius-r0 19.3 --keep 0.405 --seed 1 --out k40_n2k.json # N_p = 2110
declare -A ROWS=(
  [A1_base]="--pebble k30_n2k.json --v0-cm-s 600"
  [A2_dt01]="--pebble k30_n2k.json --v0-cm-s 600 --dt-over-tc 0.1"
  [A3_dt0025]="--pebble k30_n2k.json --v0-cm-s 600 --dt-over-tc 0.025"
  [A4_n1k]="--pebble k30_n1k.json --v0-cm-s 600"
  [A5_loose]="--pebble k30_n2k.json --v0-cm-s 600 --settle-window-tc 125 --separation-window-tc 50 --settle-v-frac 0.1 --contact-tol 2"
  [A6_n8k]="--pebble k30_n8k.json --v0-cm-s 600"
  [B_k30_v60]="--pebble k30_n2k.json --v0-cm-s 60"
  [B_k30_v200]="--pebble k30_n2k.json --v0-cm-s 200"
  [B_k30_v2000]="--pebble k30_n2k.json --v0-cm-s 2000"
  [B_k40_v60]="--pebble k40_n2k.json --v0-cm-s 60"
  [B_k40_v200]="--pebble k40_n2k.json --v0-cm-s 200"
  [B_k40_v600]="--pebble k40_n2k.json --v0-cm-s 600"
  [B_k40_v2000]="--pebble k40_n2k.json --v0-cm-s 2000"
  [B_k40_v2000_dt0025]="--pebble k40_n2k.json --v0-cm-s 2000 --dt-over-tc 0.025"
  [B_k40_v2000_dt01]="--pebble k40_n2k.json --v0-cm-s 2000 --dt-over-tc 0.1"
)
names=("$@")
[ ${#names[@]} -gt 0 ] || names=($(printf '%s\n' "${!ROWS[@]}" | sort))
for name in "${names[@]}"; do
  echo "== $name $(date -u +%T) load $(cut -d' ' -f1 /proc/loadavg)"
  # shellcheck disable=SC2086
  RAYON_NUM_THREADS=${THREADS:-2} $B run ${ROWS[$name]} --seed 1 --max-steps 400000 --no-figure \
    --out "$name" --force --json > "$name.json" 2> "$name.log"
  tail -1 "$name.log"
done
