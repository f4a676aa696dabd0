#!/usr/bin/env bash
# Wall time of one experiment four ways on this machine (BENCHMARKS.md, "Shards
# and Slurm"): `navlab run` with --jobs 1 and --jobs 2, and `navlab slurm` as 1
# shard of 2 cores and as 2 shards of 1 core on the local single-node Slurm
# (local_cluster.sh). The Slurm figures use the same 2 cores, so they show the
# overhead of sharding and merging, not a speed-up. Each merged run is checked to
# equal the local run byte for byte.
#
#   scripts/slurm/bench_shards.sh [EXPERIMENT] [EPISODES_PER_GROUP] [WORK_DIR]
#
# Needs `cargo build --release` first; runs as root (the local cluster).
set -euo pipefail
cd "$(dirname "$0")/../.."
exp=$(realpath "${1:-scripts/experiments/table1.rhai}")
per_group=${2:-10}
work=$(mkdir -p "${3:-out/bench_shards}" && realpath "${3:-out/bench_shards}")
navlab=$(realpath target/release/navlab)
rm -rf "$work"/{jobs1,jobs2,slurm1,slurm2}

now() { date +%s.%N; }
load() { cut -d' ' -f1-3 /proc/loadavg; }
report() { printf '%-28s %8.1f s   load before %s, after %s\n' "$1" "$2" "$3" "$(load)"; }

for j in 1 2; do
    l=$(load); t=$(now)
    "$navlab" run "$exp" --episodes "$per_group" --jobs "$j" --out "$work/jobs$j" >/dev/null 2>&1
    report "navlab run --jobs $j" "$(awk "BEGIN{print $(now) - $t}")" "$l"
done
cmp "$work/jobs1/episodes.jsonl" "$work/jobs2/episodes.jsonl"

bash scripts/slurm/local_cluster.sh start "$work/cluster" >/dev/null
trap 'bash scripts/slurm/local_cluster.sh stop "$work/cluster"' EXIT
export SLURM_CONF="$work/cluster/slurm.conf"
for shards in 1 2; do
    cpus=$(( 2 / shards ))
    l=$(load); t=$(now)
    ids=$("$navlab" slurm "$exp" --shards "$shards" --cpus-per-task "$cpus" \
        --episodes "$per_group" --out "$work/slurm$shards" --submit 2>/dev/null)
    merge=$(echo "$ids" | sed -n 's/.*merge job \([0-9]*\).*/\1/p')
    while :; do
        state=$(scontrol show job "$merge" | sed -n 's/.*JobState=\([A-Z]*\).*/\1/p')
        case "$state" in
            COMPLETED) break ;;
            PENDING|RUNNING|CONFIGURING|COMPLETING) sleep 0.5 ;;
            *) echo "merge job $merge ended $state" >&2; exit 1 ;;
        esac
    done
    report "slurm $shards shard(s) x $cpus core(s)" "$(awk "BEGIN{print $(now) - $t}")" "$l"
    cmp "$work/jobs1/episodes.jsonl" "$work/slurm$shards/episodes.jsonl"
    cmp "$work/jobs1/summary.csv" "$work/slurm$shards/summary.csv"
done
echo "all four runs wrote the same episodes.jsonl"
