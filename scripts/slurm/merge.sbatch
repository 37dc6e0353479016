#!/usr/bin/env bash
# Merge an octohil campaign's shards: OUT/merged.json (the merge's --json
# output) and OUT/runs.csv. Submitted by scripts/slurm/submit with
# --dependency=afterok on the array, so it runs once every shard succeeded.
# Either both files are there and complete, or neither is: a failed merge
# (say a shard missing) leaves merged.json.failed and runs.csv.failed instead.
#
# Environment: OUT (the output directory), OCTOHIL (default `octohil`).
#
#SBATCH --job-name=octohil-merge
#SBATCH --output=%x-%j.out
#SBATCH --ntasks=1
set -euo pipefail

die() {
  echo "merge.sbatch: $*" >&2
  exit 2
}

[[ -n ${OUT:-} ]] || die "OUT is not set (the output directory; submit with scripts/slurm/submit)"
[[ -d $OUT ]] || die "output directory '$OUT' does not exist on $(hostname)"
OCTOHIL=${OCTOHIL:-octohil}
command -v "$OCTOHIL" >/dev/null || die "octohil binary '$OCTOHIL' not found on $(hostname) (set OCTOHIL)"

rm -f "$OUT/merged.json" "$OUT/runs.csv" "$OUT/merged.json.failed" "$OUT/runs.csv.failed"
tmp="$OUT/.merged.json.${SLURM_JOB_ID:-$$}.tmp"
trap 'rm -f "$tmp"' EXIT
if "$OCTOHIL" campaign merge "$OUT" --json --csv "$OUT/runs.csv" >"$tmp"; then
  mv -f "$tmp" "$OUT/merged.json"
else
  rc=$?
  mv -f "$tmp" "$OUT/merged.json.failed"
  [[ ! -e $OUT/runs.csv ]] || mv -f "$OUT/runs.csv" "$OUT/runs.csv.failed"
  die "octohil campaign merge failed (exit $rc); its output is in $OUT/merged.json.failed"
fi
