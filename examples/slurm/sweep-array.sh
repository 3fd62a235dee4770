#!/bin/bash
#SBATCH --job-name=sweep
#SBATCH --array=0-11
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
# A sweep as one array: task i runs the noise study (Table 2: final errors under 1 px of
# image noise) of one (scenario, method) pair into sweep/SCENARIO/METHOD: 3 scenarios x 4
# methods = 12 tasks, --array=0-11 (task i: scenario i / 4, method i % 4). Edit the lists and
# --array together (a scenario is a built-in name or a file path from the submission
# directory); sweep-table.sh collects the results into one table.
set -euo pipefail
scenarios=(general-motion pure-translation large-rotation)
methods=(trifocal ibvs pbvs 2.5d)
tasks=$((${#scenarios[@]} * ${#methods[@]}))
if [ "${SLURM_ARRAY_TASK_COUNT}" -ne "$tasks" ] || [ "${SLURM_ARRAY_TASK_MIN}" -ne 0 ]; then
    echo "error: sweep-array.sh needs --array=0-$((tasks - 1)), got ${SLURM_ARRAY_TASK_COUNT} tasks from ${SLURM_ARRAY_TASK_MIN}" >&2
    exit 2
fi
i=${SLURM_ARRAY_TASK_ID}
scenario=${scenarios[i / ${#methods[@]}]}
method=${methods[i % ${#methods[@]}]}
trifocal-servo study noise --scenario "$scenario" --methods "$method" \
    --runs "${RUNS:-500}" --seed 7 --threads "${SLURM_CPUS_PER_TASK}" \
    --out "sweep/$scenario/$method"
