#!/usr/bin/env bash
# Zero-shot transfer (issue 14): the grid's paper-budget winners, trained in one paper maze,
# driven in the 100 held-out generated mazes (one mover draw each); seed-major so that a
# stopped run holds balanced results.
cd "$(dirname "$0")/../../.." && { [ ! -f .venv/bin/activate ] || . .venv/bin/activate; }
HELD="random:100@1000:movers=1"
for s in 0 1 2 3 4 5 6 7 8 9; do
  for maze in smaze zigzag dynamic; do
    for algo in neat-nc neat; do
      run=docs/experiment/results/runs/$algo-$maze-s$s
      d=runs/gen/transfer/$algo-$maze-s$s; mkdir -p $d
      [ -f $d/eval-held.json ] || neatnc evaluate $run --mazes "$HELD" --phases 1 --out $d/eval-held.json --quiet
    done
  done
done
