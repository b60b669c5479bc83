#!/usr/bin/env bash
# Generalisation, issue 24's levers: NEAT-NC with the geodesic fitness (progress along the maze),
# everything else as the pilot (30 training mazes, K = 3 per generation, paper budget), evaluated
# on the same 100 held-out mazes and the paper's three. K=, POP=, GENS= change the recipe, VAL=1
# picks the winner on 20 validation mazes (--validation-mazes random:20@500:movers=1), M=N trains
# in the same 30 mazes with N movers each instead of one, CUR=G spends the first G generations
# in 30 small mazes (2 x 2 cells, one mover each: --curriculum-mazes
# random:30@2000:cols=2:rows=2:movers=1) and the rest in the 30 training mazes, NOV=1 breeds for
# novelty (evolve --novelty; the fitness still picks the winner), MV=V shows the movers apart from
# the walls in the border cells (--cells spine:mover_value=V: a cell only a mover occupies reads V),
# AHEAD=S shows each mover also where it will be over the next S seconds (--cells spine:ahead=S),
# ROUTE=1 trains in the 30 mazes with their movers on the start's route to the goal (on_route=1),
# SLOW=F spends the first SLOWG (default 5) generations in the same 30 mazes with movers at F times
# their speed (--curriculum-mazes random:30@0:movers=1:mover_speed=F), the rest at full speed.
# The folder's name says which: neat-nc-geo[-kK][-pPOP][-gGENS][-v][-mN][-cG][-n][-mvV][-aS][-r][-slowF[xG]]-sS;
# SEEDS= picks seeds; NOMOVERS=1 also evaluates on the held-out mazes without their mover.
# Resumable; one core per shell.
cd "$(dirname "$0")/../../.." && { [ ! -f .venv/bin/activate ] || . .venv/bin/activate; }
M=${M:-1}; TRAIN="random:30@0:movers=$M${ROUTE:+:on_route=1}"; HELD="random:100@1000:movers=1"
K=${K:-3}; POP=${POP:-50}; GENS=${GENS:-10}; VALSET="random:20@500:movers=1"
TAG=""; [ "$K" = 3 ] || TAG="$TAG-k$K"; [ "$POP" = 50 ] || TAG="$TAG-p$POP"; [ "$GENS" = 10 ] || TAG="$TAG-g$GENS"
EXTRA=(); [ -z "$VAL" ] || { TAG="$TAG-v"; EXTRA=(--validation-mazes "$VALSET"); }
[ "$M" = 1 ] || TAG="$TAG-m$M"
[ -z "$CUR" ] || { TAG="$TAG-c$CUR"; EXTRA+=(--curriculum-mazes "random:30@2000:cols=2:rows=2:movers=1" --curriculum-generations "$CUR"); }
[ -z "$NOV" ] || { TAG="$TAG-n"; EXTRA+=(--novelty); }
CELLS=()
[ -z "$MV" ] || { TAG="$TAG-mv$MV"; CELLS+=("mover_value=$MV"); }
[ -z "$AHEAD" ] || { TAG="$TAG-a$AHEAD"; CELLS+=("ahead=$AHEAD"); }
[ -z "$ROUTE" ] || TAG="$TAG-r"
[ -z "$SLOW" ] || { SLOWG=${SLOWG:-5}; TAG="$TAG-slow$SLOW"; [ "$SLOWG" = 5 ] || TAG="${TAG}x$SLOWG"
  EXTRA+=(--curriculum-mazes "$TRAIN:mover_speed=$SLOW" --curriculum-generations "$SLOWG"); }
[ ${#CELLS[@]} = 0 ] || EXTRA+=(--cells "spine:$(IFS=,; echo "${CELLS[*]}")")
for s in ${SEEDS:-0 1 2 3 4}; do
  d=runs/gen/neat-nc-geo$TAG-s$s
  [ -f $d/result.json ] || neatnc evolve --algo neat-nc --fitness geodesic --train-mazes "$TRAIN" \
    --mazes-per-generation $K --generations $GENS --pop $POP --seed $s --workers 1 --out $d --quiet "${EXTRA[@]}" \
    || neatnc evolve --resume $d --workers 1 --quiet
  [ -f $d/eval-held.json ] || neatnc evaluate $d --mazes "$HELD" --phases 1 --out $d/eval-held.json --quiet
  [ -f $d/eval-paper.json ] || neatnc evaluate $d --mazes smaze,dynamic,zigzag --phases 3 --out $d/eval-paper.json --quiet
  [ -z "$NOMOVERS" ] || [ -f $d/eval-held-nomovers.json ] || neatnc evaluate $d --mazes "${HELD%:movers=1}" --phases 1 --out $d/eval-held-nomovers.json --quiet
done
