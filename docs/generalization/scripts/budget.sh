#!/usr/bin/env bash
# Generalisation, budget (issue 14): NEAT-NC on the family as in pilot.sh but 30 generations
# (3 x the paper's budget), seeds 0-4, evaluated on the same 100 held-out mazes. One core.
cd "$(dirname "$0")/../../.." && { [ ! -f .venv/bin/activate ] || . .venv/bin/activate; }
TRAIN="random:30@0:movers=1"; HELD="random:100@1000:movers=1"
for s in 0 1 2 3 4; do
  d=runs/gen/budget/neat-nc-g30-s$s
  [ -f $d/result.json ] || neatnc evolve --algo neat-nc --train-mazes "$TRAIN" --mazes-per-generation 3 \
    --generations 30 --pop 50 --seed $s --workers 1 --out $d --quiet || neatnc evolve --resume $d --workers 1 --quiet
  [ -f $d/eval-held.json ] || neatnc evaluate $d --mazes "$HELD" --phases 1 --out $d/eval-held.json --quiet
done
