#!/bin/bash
# Generate a rotordx dataset as a Slurm job array: one shard per array task, then merge.
#
#   sbatch --array=0-15 deploy/slurm/generate.sbatch datasets/specs/default.toml /scratch/$USER/default
#   # after the array finishes (e.g. with --dependency=afterok:<jobid>):
#   rotordx dataset merge --out /scratch/$USER/default /scratch/$USER/default/shard-*
#
# Each shard is independent and resumable: a preempted task re-run with the same index
# verifies what it already wrote and produces only what is missing.
#SBATCH --job-name=rotordx-generate
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --requeue
set -euo pipefail
SPEC=${1:?usage: generate.sbatch SPEC OUT_DIR}
OUT=${2:?usage: generate.sbatch SPEC OUT_DIR}
N=${SLURM_ARRAY_TASK_COUNT:?run as a job array (--array=0-N)}
I=${SLURM_ARRAY_TASK_ID:?run as a job array}
# Array indices must be 0..N-1 (the shard index is the task id).
rotordx generate "$SPEC" --out "$OUT/shard-$I" --shard "$I/$N" --threads "${SLURM_CPUS_PER_TASK:-1}" --signals npy
