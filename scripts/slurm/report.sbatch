#!/bin/bash
# Merges the shards of reproduce.sbatch: renders OUT/index.html, index.md, summary.json
# and figures from whatever the shards left in OUT.
#SBATCH --job-name=splat-report
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=splat-report-%j.log
set -uo pipefail
LEVEL=${LEVEL:-coarse}
OUT=${OUT:-reports/$LEVEL}
./target/release/splat report "$OUT"
