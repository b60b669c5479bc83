#!/usr/bin/env bash
# Copy the records of the finished geodesic-recipe runs (runs/gen/neat-nc-geo*-sS and
# ppo-cells-geo*-sS: evaluations, result, spec, per-generation stats and the winner's JSON; no
# pickles) into docs/generalization/results/, where the document's tables are read from.
cd "$(dirname "$0")/../../.."
for d in runs/gen/neat-nc-geo*-s* runs/gen/ppo-cells-geo*-s*; do
  [ -f "$d/eval-held.json" ] || continue
  t=docs/generalization/results/$(basename "$d"); mkdir -p "$t"
  for f in eval-held.json eval-paper.json eval-held-nomovers.json result.json run.json stats.json winner.json; do
    [ -f "$d/$f" ] && cp "$d/$f" "$t/"
  done
done
