#!/usr/bin/env bash
# Synthesises the training set on a SLURM cluster: one array task per shard, each writing its own
# folder, then one dependent job that copies the shards' chunks together and writes the dataset.
#
#   scripts/synth-slurm.sh OUT [SHARDS] [-- extra synth flags]
#
# OUT/shard_<i> holds shard i's chunks (resumable: resubmitting the script continues every shard
# where it stopped); OUT/merged gets shadowhand.pt, grasps.json and manifest.json, the same files an
# unsharded run writes (crates/synth/tests/shards.rs checks that byte for byte). Each task runs
# `gagrasp synth` on one core; set GAGRASP to the binary (default: gagrasp on PATH) and
# GAGRASP_SHARED to the folder holding data/multidex (default: ../shared). SLURM options
# (partition, account, time) go in SBATCH_* environment variables, which sbatch reads.
set -euo pipefail

if [[ $# -lt 1 ]]; then
    echo "usage: $0 OUT [SHARDS] [-- extra synth flags]" >&2
    exit 2
fi
out=$1
shift
shards=16
if [[ $# -gt 0 && $1 != "--" ]]; then
    shards=$1
    shift
fi
[[ $# -gt 0 && $1 == "--" ]] && shift
extra=("$@")

gagrasp=${GAGRASP:-gagrasp}
shared=${GAGRASP_SHARED:-../shared}
objects=$shared/data/multidex/objects
split=$shared/data/multidex/split_train_validate_objects.json
for f in "$objects" "$split"; do
    [[ -e $f ]] || { echo "$0: $f does not exist (set GAGRASP_SHARED)" >&2; exit 1; }
done
command -v sbatch >/dev/null || { echo "$0: sbatch not found: this script submits SLURM jobs" >&2; exit 1; }

mkdir -p "$out/logs"
synth=("$gagrasp" synth --objects "$objects" --split "$split" --per-object 250 --per-test-object 100
    --seed 0 --optimizer anneal --steps 800 --skip-missing --threads 1 --no-progress "${extra[@]}")

array=$(sbatch --parsable --array=0-$((shards - 1)) --cpus-per-task=1 \
    --job-name=gagrasp-synth --output="$out/logs/shard_%a.log" \
    --wrap="i=\$SLURM_ARRAY_TASK_ID; resume=; [ -d $out/shard_\$i/chunks ] && resume=--resume; \
${synth[*]} --shard \$i/$shards --out $out/shard_\$i \$resume")

sbatch --dependency=afterok:"$array" --cpus-per-task=1 --job-name=gagrasp-merge \
    --output="$out/logs/merge.log" \
    --wrap="mkdir -p $out/merged/chunks && for s in $out/shard_*/chunks; do cp -r \$s/. $out/merged/chunks/; done; \
${synth[*]} --out $out/merged --merge-only"

echo "submitted array job $array ($shards shards) and its merge into $out/merged"
