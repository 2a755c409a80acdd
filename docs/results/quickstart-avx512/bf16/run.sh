#!/bin/bash
# What produced this folder, run after the quick start in the work folder holding quickstart/:
# the quick start's EquivDP3 cell trained again under bf16 autocast (nothing else changed),
# then it and the quick start's fp32 planner on 50 seeded ID episodes each.
set -e
export OMP_NUM_THREADS=1
equivdp3 train --dataset quickstart/data/pick_place.zarr --encoder equivdp3 --n-demo 10 --preset cpu \
  --seed 42 --out bf16/equivdp3 --max-steps 750 --set batch_size=16 --set lr=1e-3 \
  --set warmup_steps=50 --set precision=bf16 --threads 1
for P in quickstart/runs/pick_place/equivdp3/n10/seed42 bf16/equivdp3; do
  equivdp3 eval --policy $P --condition id --episodes 50 --workers 2 --out $P/eval50/id
done
