#!/usr/bin/env bash
# Generalisation, issue 24's PPO recipe: PPO on the cells with the geodesic reward (progress along
# the maze), trained in the pilot's 30 mazes (a new one every episode, 8 robots a rollout), then
# evaluated on the same 100 held-out mazes and the paper's three. STEPS= changes the budget
# (default 500000, the pilot's), FIT=paper gives the pilot's reward, LSTM=1 trains RecurrentPPO
# (train-ppo --recurrent); SEEDS= picks seeds.
# Folders: runs/gen/ppo-cells-geo[-lstm][-tSTEPS]-sS. Resumable; one core per shell.
cd "$(dirname "$0")/../../.." && { [ ! -f .venv/bin/activate ] || . .venv/bin/activate; }
TRAIN="random:30@0:movers=1"; HELD="random:100@1000:movers=1"
FIT=${FIT:-geodesic}; STEPS=${STEPS:-500000}
TAG="-cells"; [ "$FIT" = geodesic ] && TAG="$TAG-geo"; EXTRA=()
[ -z "$LSTM" ] || { TAG="$TAG-lstm"; EXTRA=(--recurrent); }; [ "$STEPS" = 500000 ] || TAG="$TAG-t$STEPS"
for s in ${SEEDS:-0 1 2 3 4}; do
  d=runs/gen/ppo$TAG-s$s
  [ -f $d/result.json ] || neatnc train-ppo --observation cells --fitness "$FIT" --train-mazes "$TRAIN" \
    --envs 8 --steps "$STEPS" --seed $s --out $d --quiet "${EXTRA[@]}" || neatnc train-ppo --resume $d --quiet
  [ -f $d/eval-held.json ] || neatnc evaluate $d --mazes "$HELD" --phases 1 --out $d/eval-held.json --quiet
  [ -f $d/eval-paper.json ] || neatnc evaluate $d --mazes smaze,dynamic,zigzag --phases 3 --out $d/eval-paper.json --quiet
done
