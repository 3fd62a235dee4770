#!/bin/bash
#SBATCH --job-name=basin-merge
#SBATCH --time=00:30:00
# Merges the shards of basin-array.sh into basin/ (study.json, study.md, figures,
# report.html): sbatch --dependency=afterok:JOBID basin-merge.sh. It refuses, naming the
# array task and the episodes, if a shard is missing, unfinished or truncated.
set -euo pipefail
trifocal-servo study merge shards/* --out basin
