#!/usr/bin/env bash
# Copy the finished issue-39 runs (runs/gen39/*-sS with a result.json) into
# docs/generalization/results/gen39/: run folders that `neatnc evaluate` (and the benchmark) take
# as they are (run.json, maze.json, config.ini, winner.json, validation.json) with their records
# (result, per-generation stats, evaluations); no pickles.
cd "$(dirname "$0")/../../.."
for d in runs/gen39/*-s*; do
  [ -f "$d/result.json" ] || continue
  t=docs/generalization/results/gen39/$(basename "$d"); mkdir -p "$t"
  for f in run.json maze.json config.ini winner.json validation.json result.json stats.json "$d"/eval-*.json; do
    f=$(basename "$f"); [ -f "$d/$f" ] && cp "$d/$f" "$t/"
  done
done
