#!/bin/bash
# One task of a cad2sg batch on a Slurm job array: task K of N converts shard K/N of the
# inputs (split by file size, the same split in every task), into OUT, with its own resume
# journal (OUT/.cad2sg-batch/journal-K-of-N.jsonl): a requeued or resubmitted task skips the
# files it finished. Its summary goes to OUT/.cad2sg-batch/summary-K-of-N.json, which
# batch-merge.sbatch joins.
#
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm/batch-array.sbatch IN OUT [cad2sg options])
#   sbatch --dependency=afterany:$jid scripts/slurm/batch-merge.sbatch OUT 16
#
# IN: a directory, or several inputs in a manifest (--manifest FILE as an option, IN = "").
# The array's indices must be one range (0-15, 1-16 or with a step); N is the number of tasks.
# CAD2SG names the executable (default: cad2sg on PATH). Workers per task: --jobs (default 2,
# or the task's CPUs when Slurm gives them).
#SBATCH --job-name=cad2sg-batch
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
in=$1
out=$2
shift 2
cad2sg=${CAD2SG:-cad2sg}
step=${SLURM_ARRAY_TASK_STEP:-1}
n=${SLURM_ARRAY_TASK_COUNT:?not a job array task (sbatch --array=...)}
k=$(( (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN) / step + 1 ))
jobs=${SLURM_CPUS_PER_TASK:-2}
mkdir -p "$out/.cad2sg-batch"
inputs=()
if [ -n "$in" ]; then inputs=("$in"); fi
rc=0
"$cad2sg" "${inputs[@]}" -o "$out" --shard "$k/$n" --jobs "$jobs" \
  --json "$out/.cad2sg-batch/summary-$k-of-$n.json" "$@" || rc=$?
# 6: the task finished and some files failed; that is the merge's news, not a failed task.
if [ "$rc" -eq 6 ]; then exit 0; fi
exit "$rc"
