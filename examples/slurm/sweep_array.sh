#!/usr/bin/env bash
# A sharded gaitlab sweep on Slurm: one job-array task per shard, then a merge job that runs
# once every shard has succeeded. The merged outputs (sweep.csv, sweep.svg, manifest.json) are
# those of a single unsharded run: a brute-force sweep merges bit for bit.
#
#   examples/slurm/sweep_array.sh submit       # submits the array and the dependent merge job
#
# The same script is the array task (`shard`, run by Slurm with SLURM_ARRAY_TASK_ID set) and
# the merge job (`merge`). Settings come from the environment (exported to the jobs):
#
#   N            number of shards = array tasks                    (default 8)
#   OUT          output directory; shards go to $OUT/shard_K, the result to $OUT/merged
#                                                                  (default out/sweep)
#   GAITLAB      the gaitlab command                               (default: gaitlab on PATH)
#   SWEEP_ARGS   what to sweep: everything but --shard/--out/--threads
#                (default: "pw --vary gamma=1deg:8deg:2000 --method brute --set R=0")
#   MAX_PARALLEL at most this many array tasks at once             (default: no limit)
#
# Shard K of N (K = SLURM_ARRAY_TASK_ID + 1, array indices 0..N-1) runs the K-th contiguous
# slice of the values; results depend only on the value and --seed, never on the shard or the
# thread count. Each task uses the CPUs Slurm gives it (--cpus-per-task).
#
#SBATCH --job-name=gaitlab-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=gaitlab-sweep-%A_%a.log
set -euo pipefail

N=${N:-8}
OUT=${OUT:-out/sweep}
GAITLAB=${GAITLAB:-gaitlab}
SWEEP_ARGS=${SWEEP_ARGS:-"pw --vary gamma=1deg:8deg:2000 --method brute --set R=0"}
export N OUT GAITLAB SWEEP_ARGS

# The shard of an array task: Slurm's array indices are 0-based, --shard K/N is 1-based.
shard_of() {
    local id=$1
    if ! [[ $id =~ ^[0-9]+$ ]] || ((id >= N)); then
        echo "sweep_array.sh: array index $id is outside 0..$((N - 1))" >&2
        return 2
    fi
    echo "$((id + 1))/$N"
}

case "${1:-}" in
submit)
    script=$(readlink -f "$0")
    array="0-$((N - 1))${MAX_PARALLEL:+%$MAX_PARALLEL}"
    jid=$(sbatch --parsable --export=ALL --array="$array" "$script" shard)
    sbatch --parsable --export=ALL --dependency="afterok:${jid%%;*}" --cpus-per-task=1 \
        --job-name=gaitlab-merge "$script" merge
    echo "submitted shards as job $jid and the merge after it; results in $OUT/merged"
    ;;
shard)
    : "${SLURM_ARRAY_TASK_ID:?shard: run as a Slurm array task (SLURM_ARRAY_TASK_ID unset)}"
    shard=$(shard_of "$SLURM_ARRAY_TASK_ID")
    k=${shard%/*}
    # shellcheck disable=SC2086 # SWEEP_ARGS is a word list on purpose
    "$GAITLAB" sweep $SWEEP_ARGS --shard "$shard" --threads "${SLURM_CPUS_PER_TASK:-1}" \
        --no-progress --out "$OUT/shard_$k"
    ;;
merge)
    dirs=()
    for ((k = 1; k <= N; k++)); do dirs+=("$OUT/shard_$k"); done
    "$GAITLAB" merge "${dirs[@]}" --out "$OUT/merged"
    ;;
*)
    echo "usage: $0 submit | shard | merge   (see the comments at the top)" >&2
    exit 2
    ;;
esac
