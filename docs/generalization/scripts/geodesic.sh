#!/usr/bin/env bash
# Generalisation, the first lever of issue 24: NEAT-NC with the geodesic fitness (progress along
# the maze), everything else as the pilot (30 training mazes, 3 per generation, paper budget),
# evaluated on the same 100 held-out mazes and the paper's three. Resumable; one core.
cd "$(dirname "$0")/../../.." && { [ ! -f .venv/bin/activate ] || . .venv/bin/activate; }
TRAIN="random:30@0:movers=1"; HELD="random:100@1000:movers=1"
for s in ${SEEDS:-0 1 2 3 4}; do
  d=runs/gen/neat-nc-geo-s$s
  [ -f $d/result.json ] || neatnc evolve --algo neat-nc --fitness geodesic --train-mazes "$TRAIN" \
    --mazes-per-generation 3 --generations 10 --pop 50 --seed $s --workers 1 --out $d --quiet \
    || neatnc evolve --resume $d --workers 1 --quiet
  [ -f $d/eval-held.json ] || neatnc evaluate $d --mazes "$HELD" --phases 1 --out $d/eval-held.json --quiet
  [ -f $d/eval-paper.json ] || neatnc evaluate $d --mazes smaze,dynamic,zigzag --phases 3 --out $d/eval-paper.json --quiet
done
