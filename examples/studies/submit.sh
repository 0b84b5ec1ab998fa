#!/bin/bash
# A multipole design study on a Slurm cluster: N shards as a job array, then one job that
# merges them into OUT once every shard has ended (see docs/studies.md).
#
#   submit.sh SCHEME.spec N OUT [run options...]
#
# Run it from a folder every node sees. MULTIPOLE names the binary (default: `multipole` on
# the PATH); WAIT=1 waits for the merge to end and exits with its status.
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: $0 SCHEME.spec N OUT [run options...]" >&2
    exit 2
fi
spec=$1 n=$2 out=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p shards
array=$(sbatch --parsable --array="0-$((n - 1))" "$here/shard.sbatch" "$spec" "$@")
array=${array%%;*}
echo "shards: job array $array"
# afterany, not afterok: a shard whose points failed exits 1 but holds its results, and merge
# itself refuses shards that are missing or did not finish.
wait=()
if [ "${WAIT:-0}" = 1 ]; then wait=(--wait); fi
shards=()
for ((k = 0; k < n; k++)); do shards+=("shards/$k"); done
sbatch "${wait[@]}" --parsable --job-name=multipole-merge --output=merge.log \
    --dependency="afterany:$array" \
    --wrap="\"${MULTIPOLE:-multipole}\" merge ${shards[*]} --out \"$out\""
