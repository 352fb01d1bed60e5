#!/bin/bash
# splat reproduce as a Slurm job array: each task runs one shard of the paper and
# verification cases into the same shared folder; merge with report.sbatch afterwards:
#
#   cargo build --release
#   jid=$(sbatch --parsable --array=1-4 scripts/slurm/reproduce.sbatch)
#   sbatch --dependency=afterany:$jid scripts/slurm/report.sbatch
#
# LEVEL (default coarse) and OUT (default reports/$LEVEL) come from the environment.
# Requeued or resubmitted tasks continue where they stopped (--resume): Slurm's SIGTERM
# (sent to the srun step 120 s before the time limit) makes the running case checkpoint
# and exit.
#SBATCH --job-name=splat-reproduce
#SBATCH --requeue
#SBATCH --signal=TERM@120
#SBATCH --array=1-4
#SBATCH --cpus-per-task=32
#SBATCH --time=24:00:00
#SBATCH --output=splat-reproduce-%A_%a.log
set -uo pipefail
LEVEL=${LEVEL:-coarse}
OUT=${OUT:-reports/$LEVEL}
N=${SLURM_ARRAY_TASK_COUNT:-4}
K=${SLURM_ARRAY_TASK_ID:-1}
srun ./target/release/splat reproduce --level "$LEVEL" --no-frames --shard "$K/$N" \
  --out "$OUT" --threads "${SLURM_CPUS_PER_TASK:-1}" --resume
code=$?
# 1 means a comparison failed (the merged report says which); anything above is an error.
[ "$code" -le 1 ]
