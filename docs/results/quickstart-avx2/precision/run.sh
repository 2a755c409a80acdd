#!/usr/bin/env bash
# The closed-loop int8 check: the quick start's Task 2 planners, 50 seeded ID episodes each,
# fp32 against int8. Usage: run.sh QUICKSTART_OUT [OUT]  (QUICKSTART_OUT: scripts/quickstart.sh's folder)
set -euo pipefail
runs="$1/runs/pick_place"
out="${2:-precision}"
export OMP_NUM_THREADS=1
for enc in pointnet equivdp3; do
  for p in fp32 int8; do
    equivdp3 eval --policy "$runs/$enc/n10/seed42" --condition id --episodes 50 --seed 0 \
      --workers 2 --precision "$p" --out "$out/$enc-$p" --no-progress
  done
done
