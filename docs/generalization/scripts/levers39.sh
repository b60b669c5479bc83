#!/usr/bin/env bash
# Issue 39's sensing levers at the short stream recipe (stream.sh with POP=50 GENS=10 VALN=2),
# one after another on one core: the cells with a reach that scales with the nearest wall
# (CELLS=spine:reach=auto), NEAT-NC with the radar's ranges (ALGO=neat-nc-radar), NEAT on the
# radar (ALGO=neat), then the plain cells' remaining seeds. SEEDS= (default 0) for the levers.
cd "$(dirname "$0")/../../.."
S=${SEEDS:-0}
export POP=50 GENS=10 VALN=2
CELLS=spine:reach=auto SEEDS="$S" bash docs/generalization/scripts/stream.sh
ALGO=neat-nc-radar SEEDS="$S" bash docs/generalization/scripts/stream.sh
ALGO=neat SEEDS="$S" bash docs/generalization/scripts/stream.sh
SEEDS="1 2 3 4" bash docs/generalization/scripts/stream.sh
