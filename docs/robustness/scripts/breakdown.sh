#!/bin/bash
# What is left of the default level for NEAT-NC in the S maze: each kind alone, at the edge of
# its default range, for the grid's winners (seeds 0-4) and the runs evolved under the default
# perturbations with 3 episodes per generation (the four that learned the maze). Resumable.
set -euo pipefail
R=${RESULTS:-docs/experiment/results/runs}
OUT=${OUT:-docs/robustness/results/breakdown}
mkdir -p "$OUT"
runs=("$R"/neat-nc-smaze-s{0,1,2,3,4} docs/robustness/runs/rand3/neat-nc-smaze-s{0,2,3,4})
for kl in flip:0.05 radar_noise:0.05 heading_noise:5 wheel_noise:0.05 delay:1 motor:0.8 \
          friction:0.7 mass:1.2 wheel_radius:0.97 mover_speed:1.2; do
  kind=${kl%:*}; level=${kl#*:}
  neatnc robustness "${runs[@]}" --perturb "$kind" --levels "$level" --episodes "${EPISODES:-10}" \
    --workers "${WORKERS:-2}" --out "$OUT/$kind.json" --quiet
done
