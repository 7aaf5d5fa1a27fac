#!/usr/bin/env bash
# swellsph against PySPH 1.0b2 on the thesis's Newtonian Poiseuille case, side by side on one
# machine in one run.
#
# Usage: bash benches/compare-pysph.sh PATH/TO/pysph-baseline.sh [REPS]
#
# PySPH: the peer baseline script's Morris/thesis case (30 x 70 fluid + 360 wall particles,
# quintic kernel, h = 1.6 max spacing, its standard WCSPH scheme), installed into its own venv by
# that script (first run about 3 minutes; nothing of it is kept in this repository). swellsph:
# `swellsph bench poiseuille-newtonian` (the same particle counts and kernel). Both on one
# thread, the same number of steps, interleaved A B A B ..., REPS pairs (default 5); the solver
# loop only on both sides (PySPH's "Run took", swellsph's loop wall time). Prints both medians in
# ns per particle-step and their ratio.
set -euo pipefail
BASELINE=${1:?usage: compare-pysph.sh PATH/TO/pysph-baseline.sh [REPS]}
REPS=${2:-5}
STEPS=${STEPS:-1000}
PEER=${PEER:-$HOME/.cache/pysph-peer}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BASELINE=$(cd "$(dirname "$BASELINE")" && pwd)/$(basename "$BASELINE")
mkdir -p "$PEER/runs"

# 1. PySPH installed (and warmed) by the baseline script itself, with one timing rep.
PEER=$PEER REPS=1 STEPS_STOCK=50 STEPS_MORRIS=50 bash "$BASELINE" > "$PEER/install.log" 2>&1 || {
  echo "the baseline script failed; see $PEER/install.log" >&2; exit 1; }
# 2. swellsph built.
(cd "$ROOT" && cargo build --release --bin swellsph -q)
SW="$ROOT/target/release/swellsph"

N=2460  # all particles of the case (2100 fluid + 360 wall), as the baseline script counts them
pysph_once () {
  local d="$PEER/runs/compare"
  rm -rf "$d"
  (cd "$PEER" && . venv/bin/activate && OMP_NUM_THREADS=1 python morris_poiseuille.py \
     --max-steps "$STEPS" --disable-output -q -d "$d" > "$d.out" 2>&1)
  grep -ho 'Run took: [0-9.]*' "$d"/*.log | awk '{print $3}'
}
swellsph_once () {
  local d; d=$(mktemp -d)
  "$SW" bench poiseuille-newtonian --steps "$STEPS" --threads 1 --out "$d" > /dev/null
  python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(r['wall_seconds'], r['steps'], r['particles_total'])" "$d/bench.json"
  rm -rf "$d"
}

: > "$PEER/compare.txt"
for i in $(seq "$REPS"); do
  a=$(pysph_once)
  read -r b steps n <<< "$(swellsph_once)"
  echo "$a $b $steps $n" | tee -a "$PEER/compare.txt"
done
python3 - "$PEER/compare.txt" "$STEPS" "$N" <<'PY'
import statistics, sys
rows = [list(map(float, l.split())) for l in open(sys.argv[1]) if l.strip()]
steps, n = float(sys.argv[2]), float(sys.argv[3])
pysph = statistics.median(1e9 * r[0] / (steps * n) for r in rows)
ours = statistics.median(1e9 * r[1] / (r[2] * r[3]) for r in rows)
print(f"PySPH 1.0b2  : {pysph:8.0f} ns per particle-step (median of {len(rows)}, 1 thread)")
print(f"swellsph     : {ours:8.0f} ns per particle-step (median of {len(rows)}, 1 thread)")
print(f"ratio        : {pysph / ours:8.1f} x")
PY
