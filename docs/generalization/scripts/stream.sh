#!/usr/bin/env bash
# Issue 39, training for generality: NEAT-NC (or ALGO=neat, the radar) with the geodesic fitness
# in a training stream that never repeats a maze (--train-stream default: every generation K=3
# mazes drawn fresh from grids 2x2-6x4, loops half the time, 0-3 movers at 0.7-2.0 times the
# paper's speeds; seeds from 1,000,000 up), the winner picked on a validation suite of 8
# families (VALN=3 mazes each, seeds 800000-807002: neither training, held-out nor the benchmark's
# 100000-199999), population POP (150) for GENS (40) generations. Each run is then evaluated on
# the held-out default family and the issue's table's families (one mover draw per maze).
# CELLS= gives --cells (e.g. spine:radar=1). Resumable; one core per shell; SEEDS= picks seeds.
# Folder: runs/gen39/ALGO-geo-stream[-vVALN][-pPOP][-gGENS][-kK][-cCELLS]-sS.
cd "$(dirname "$0")/../../.." && { [ ! -f .venv/bin/activate ] || . .venv/bin/activate; }
NEATNC=${NEATNC:-neatnc}
ALGO=${ALGO:-neat-nc}; POP=${POP:-150}; GENS=${GENS:-40}; K=${K:-3}; STREAM=${STREAM:-default}
V=${VALN:-3}  # validation mazes per family
VALSET="random:$V@800000:movers=1,random:$V@801000:cols=3:rows=3:movers=1,random:$V@802000:cols=2:rows=3:movers=1"
VALSET="$VALSET,random:$V@803000:cols=5:rows=4:movers=1,random:$V@804000:cols=6:rows=4:movers=1"
VALSET="$VALSET,random:$V@805000:loops=0.3:movers=1,random:$V@806000:movers=3,random:$V@807000:movers=1:mover_speed=2.0"
TAG=""; [ "$V" = 3 ] || TAG="$TAG-v$V"; [ "$POP" = 150 ] || TAG="$TAG-p$POP"; [ "$GENS" = 40 ] || TAG="$TAG-g$GENS"; [ "$K" = 3 ] || TAG="$TAG-k$K"
[ "$STREAM" = default ] || TAG="$TAG-${TAGSTREAM:?give TAGSTREAM= for a STREAM of your own}"
EXTRA=(); [ -z "$CELLS" ] || { TAG="$TAG-c$(echo "$CELLS" | tr ':,=' '_._')"; EXTRA+=(--cells "$CELLS"); }
FAMILIES="held:random:100@1000:movers=1 3x3:random:50@6000:cols=3:rows=3:movers=1"
FAMILIES="$FAMILIES 5x4:random:50@3000:cols=5:rows=4:movers=1 6x4:random:50@5000:cols=6:rows=4:movers=1"
FAMILIES="$FAMILIES loops:random:50@4000:loops=0.3:movers=1"
for s in ${SEEDS:-0 1 2 3 4}; do
  d=runs/gen39/$ALGO-geo-stream$TAG-s$s
  [ -f $d/result.json ] || $NEATNC evolve --algo $ALGO --fitness geodesic --train-stream "$STREAM" \
    --mazes-per-generation $K --generations $GENS --pop $POP --seed $s --workers 1 --out $d --quiet \
    --validation-mazes "$VALSET" "${EXTRA[@]}" || $NEATNC evolve --resume $d --workers 1 --quiet
  for f in $FAMILIES; do
    name=${f%%:*}; set=${f#*:}
    [ -f $d/eval-$name.json ] || $NEATNC evaluate $d --mazes "$set" --phases 1 --out $d/eval-$name.json --quiet
  done
done
