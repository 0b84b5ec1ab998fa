#!/bin/bash
# One shard of a multipole design study, as a task of a Slurm job array: task K of N runs the
# sweep points whose index modulo N is K into shards/K (see docs/studies.md).
#
#   sbatch --array=0-7 shard.sbatch SCHEME.spec [run options...]
#
#SBATCH --job-name=multipole-shard
#SBATCH --cpus-per-task=1
#SBATCH --output=shards/%a.log
set -euo pipefail
spec=$1
shift
"${MULTIPOLE:-multipole}" run "$spec" "$@" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --out "shards/$SLURM_ARRAY_TASK_ID"
