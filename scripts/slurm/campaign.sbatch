#!/usr/bin/env bash
# One shard of an octohil campaign: run as one task of a Slurm job array, task
# I of an array 0..N-1 runs shard I/N and writes OUT/shard-I-of-N.jsonl.
# Submit it with scripts/slurm/submit, which sets the environment below and
# sends the job's output to OUT/slurm-logs/ (an #SBATCH line cannot expand a
# variable, so the --output here is only the fallback for a bare sbatch).
#
# Environment (passed by sbatch's --export, the default being ALL):
#   CAMPAIGN  the campaign file (an absolute path: the job's cwd may differ)
#   OUT       the output directory
#   SHARDS    N, the number of shards (the array must be 0..N-1)
#   OCTOHIL   the octohil binary (default: `octohil` on PATH)
#
#SBATCH --job-name=octohil-campaign
#SBATCH --output=%x-%A_%a.out
#SBATCH --ntasks=1
set -euo pipefail

die() {
  echo "campaign.sbatch: $*" >&2
  exit 2
}

[[ -n ${CAMPAIGN:-} ]] || die "CAMPAIGN is not set (the campaign file; submit with scripts/slurm/submit)"
[[ -n ${OUT:-} ]] || die "OUT is not set (the output directory)"
[[ -n ${SHARDS:-} ]] || die "SHARDS is not set (the number of shards, the array's size)"
[[ -n ${SLURM_ARRAY_TASK_ID:-} ]] || die "SLURM_ARRAY_TASK_ID is not set: submit as a job array, --array=0-$((${SHARDS:-1} - 1))"
[[ $SHARDS =~ ^[1-9][0-9]*$ ]] || die "SHARDS=$SHARDS is not a positive integer"
((SLURM_ARRAY_TASK_ID < SHARDS)) || die "array task $SLURM_ARRAY_TASK_ID is outside 0..$((SHARDS - 1)) (SHARDS=$SHARDS)"
OCTOHIL=${OCTOHIL:-octohil}
command -v "$OCTOHIL" >/dev/null || die "octohil binary '$OCTOHIL' not found on $(hostname) (set OCTOHIL)"
[[ -r $CAMPAIGN ]] || die "campaign file '$CAMPAIGN' is not readable on $(hostname)"
[[ -d $OUT ]] || die "output directory '$OUT' does not exist on $(hostname)"

echo "campaign.sbatch: job ${SLURM_ARRAY_JOB_ID:-?}_$SLURM_ARRAY_TASK_ID on $(hostname): shard $SLURM_ARRAY_TASK_ID/$SHARDS of $CAMPAIGN, jobs ${SLURM_CPUS_PER_TASK:-1}" >&2
exec "$OCTOHIL" campaign run "$CAMPAIGN" --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" --out "$OUT" --jobs "${SLURM_CPUS_PER_TASK:-1}"
