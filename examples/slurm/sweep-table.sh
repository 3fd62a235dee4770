#!/bin/bash
#SBATCH --job-name=sweep-table
#SBATCH --time=00:05:00
# The sweep of sweep-array.sh as one table, sweep/table.md (each study's row for its method):
# sbatch --dependency=afterok:JOBID sweep-table.sh, or run it directly.
set -euo pipefail
studies=(sweep/*/*/study.md)
[ -f "${studies[0]}" ] || { echo "error: no sweep/SCENARIO/METHOD/study.md here" >&2; exit 1; }
table=sweep/table.md
{
    header=$(grep -m1 '^| method |' "${studies[0]}")
    echo "| scenario $header"
    pipes=${header//[^|]/} # one more than the columns of a study: the scenario's
    echo "|${pipes//|/---|}"
    for study in "${studies[@]}"; do
        scenario=$(basename "$(dirname "$(dirname "$study")")")
        method=$(basename "$(dirname "$study")")
        row=$(grep -m1 -F "| $method |" "$study") || {
            echo "error: $study has no row for $method" >&2
            exit 1
        }
        echo "| $scenario $row"
    done
} >"$table.partial"
mv "$table.partial" "$table"
cat "$table"
