#!/bin/bash
#SBATCH --job-name=basin
#SBATCH --array=1-100
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
# One shard of a convergence-domain study (all methods) per array task, into shards/K.
# SAMPLES sets the study's size, --array the number of shards; the merged study does not
# depend on how it was split. Rerun one task: `scontrol requeue JOBID_K` while Slurm remembers
# the job, or `SHARD=K/100 sbatch --array=K basin-array.sh`.
set -euo pipefail
trifocal-servo study basin --samples "${SAMPLES:-1000000}" --seed 7 \
    --shard "${SHARD:-slurm}" --threads "${SLURM_CPUS_PER_TASK}" \
    --out "shards/${SLURM_ARRAY_TASK_ID}"
