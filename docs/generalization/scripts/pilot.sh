#!/usr/bin/env bash
# Generalisation pilot (issue 14): train on 30 generated mazes (3 per generation, paper budget),
# evaluate on 100 held-out generated mazes and on the paper's three. One core per shell.
cd "$(dirname "$0")/../../.." && { [ ! -f .venv/bin/activate ] || . .venv/bin/activate; }
TRAIN="random:30@0:movers=1"; HELD="random:100@1000:movers=1"
for algo in neat-nc neat; do
  for s in 0 1 2 3 4; do
    d=runs/gen/$algo-s$s
    [ -f $d/result.json ] || neatnc evolve --algo $algo --train-mazes "$TRAIN" --mazes-per-generation 3 \
      --generations 10 --pop 50 --seed $s --workers 1 --out $d --quiet || neatnc evolve --resume $d --workers 1 --quiet
    [ -f $d/eval-held.json ] || neatnc evaluate $d --mazes "$HELD" --phases 1 --out $d/eval-held.json --quiet
    [ -f $d/eval-paper.json ] || neatnc evaluate $d --mazes smaze,dynamic,zigzag --phases 3 --out $d/eval-paper.json --quiet
  done
done
# OBS=cells runs one observation only, SEEDS="3 4" some seeds only (shells side by side on
# disjoint seeds use one core each)
for obs in ${OBS:-radar cells}; do
  for s in ${SEEDS:-0 1 2 3 4}; do
    d=runs/gen/ppo-$obs-s$s
    [ -f $d/result.json ] || neatnc train-ppo --observation $obs --train-mazes "$TRAIN" --envs 8 --steps 500000 \
      --seed $s --out $d --quiet || neatnc train-ppo --resume $d --quiet
    [ -f $d/eval-held.json ] || neatnc evaluate $d --mazes "$HELD" --phases 1 --out $d/eval-held.json --quiet
    [ -f $d/eval-paper.json ] || neatnc evaluate $d --mazes smaze,dynamic,zigzag --phases 3 --out $d/eval-paper.json --quiet
  done
done
