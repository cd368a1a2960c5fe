#!/bin/bash
# The merge of a cad2sg batch run as a Slurm job array (batch-array.sbatch): joins the N
# task summaries into OUT/summary.json and OUT/summary.csv, the report a single machine
# would have written. Submit it with --dependency=afterany:ARRAY_JOB_ID; it fails (exit 2)
# if a task left no summary, exit 6 when some files failed.
#
#   sbatch --dependency=afterany:$jid scripts/slurm/batch-merge.sbatch OUT N
#SBATCH --job-name=cad2sg-merge
set -euo pipefail
out=$1
n=$2
cad2sg=${CAD2SG:-cad2sg}
summaries=()
for k in $(seq 1 "$n"); do summaries+=("$out/.cad2sg-batch/summary-$k-of-$n.json"); done
exec "$cad2sg" batch-merge "${summaries[@]}" --json "$out/summary.json" --csv "$out/summary.csv"
