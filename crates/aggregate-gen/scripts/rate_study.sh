#!/usr/bin/env bash
# Rate study (docs/validation.md, "Rate study"): one BCCA cell compressed straight to phi = 0.3 at strain rate R,
# in chunks of --max-steps so a killed job loses at most one chunk. Usage: N SEED R OUTDIR
set -euo pipefail
N=$1; SEED=$2; R=$3; D=$4; BIN=${BIN:-target/release}; BIN=$(cd "$BIN" && pwd)
CHUNK=${CHUNK:-200000}
mkdir -p "$D"; cd "$D"
export RAYON_NUM_THREADS=1
[ -f bcca.json ] || $BIN/aggregate-gen bcca --monomers "$N" --seed "$SEED" --out bcca.json
k=0
while [ -f "ck_$k.json" ]; do k=$((k+1)); done
prev=bcca.json; [ "$k" -gt 0 ] && prev="ck_$((k-1)).json"
start=$(date +%s)
while true; do
  if [ "$k" -gt 0 ] && python3 -c "import json,sys; d=json.load(open('$prev')); sys.exit(0 if d['provenance'][-1]['parameters']['reached_target'] else 1)"; then
    break
  fi
  /usr/bin/time -f "%e s wall %U s user %M KB" $BIN/aggregate-gen compress --input "$prev" --phi 0.3 \
     --strain-rate "$R" --max-steps "$CHUNK" --out "ck_$k.json.tmp" --pressure-csv "p_$k.csv" 2>>log.txt
  mv "ck_$k.json.tmp" "ck_$k.json"
  prev="ck_$k.json"; k=$((k+1))
  echo "chunk $k done $(date -u +%FT%TZ)" >> log.txt
done
cp "$prev" final.json
echo "finished $(date -u +%FT%TZ) chunks $k" >> log.txt
