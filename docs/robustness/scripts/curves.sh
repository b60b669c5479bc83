#!/bin/bash
# Robustness curves of docs/robustness.md: the grid's winners (NEAT-NC and NEAT, seeds 0-2, in
# the paper's three mazes), the wall follower, and, where they exist, the PPO runs and the
# NEAT-NC runs evolved under randomisation (RAND=folder). Resumable: run it again to go on.
#   bash docs/robustness/scripts/curves.sh            # every kind
#   KINDS="flip delay" EPISODES=5 bash docs/robustness/scripts/curves.sh
set -euo pipefail
R=${RESULTS:-docs/experiment/results/runs}
OUT=${OUT:-docs/robustness/results}
EPISODES=${EPISODES:-5}
mkdir -p "$OUT"
runs=()
for maze in smaze dynamic zigzag; do
  for algo in neat-nc neat; do
    for seed in ${SEEDS:-0 1 2}; do runs+=("$R/$algo-$maze-s$seed"); done
  done
done
for extra in ${PPO:-} ; do runs+=("$extra"); done
declare -A LEVELS=(
  [default]=0,0.5,1,1.5,2
  [flip]=0,0.02,0.05,0.1,0.2
  [radar_noise]=0,0.05,0.1,0.2,0.4
  [radar_dropout]=0,0.05,0.1,0.2,0.4
  [heading_noise]=0,5,10,20,45
  [wheel_noise]=0,0.05,0.1,0.2,0.4
  [delay]=0,1,2,3,5
  [friction]=0.05,0.1,0.3,1,2
  [mass]=0.5,1,1.5,2,3
  [motor]=0.25,0.5,1,1.5
  [wheel_radius]=0.8,0.9,1,1.1,1.2
  [mover_speed]=0.5,1,1.5,2
)
for kind in ${KINDS:-default delay flip wheel_noise mover_speed friction mass motor heading_noise radar_noise radar_dropout wheel_radius}; do
  neatnc robustness "${runs[@]}" --algo wall-follower --mazes smaze,dynamic,zigzag \
    --perturb "$kind" --levels "${LEVELS[$kind]}" --episodes "$EPISODES" \
    --workers "${WORKERS:-2}" --out "$OUT/$kind.json" --png "$OUT/$kind.png" --quiet
done
