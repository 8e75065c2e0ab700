#!/usr/bin/env bash
# Rebuilds every report of docs/results on one dataset and one GAGrasp checkpoint: the paper's
# experiments with every generator's grasps scored as `gagrasp sample` returns them (polished and
# ranked), clean `strict` success first.
#
#   scripts/rescore.sh [DATA] [CHECKPOINT] [STEP ...]
#
# DATA defaults to data/synth, CHECKPOINT to checkpoints/gagrasp; the steps (default: all,
# in this order) are refinement, ood-poses, lambda-sweep, object-size, data-efficiency, params.
# Resumable: each score lands in the ledger docs/results/scores as it is computed and each
# baseline the experiments train is kept (and resumed) in runs/experiments, so running the script
# again skips what is done. Commit docs/results after each step: the ledger is what survives a
# machine. Set GAGRASP to the binary (default: target/release/gagrasp) and FRACTIONS to the
# training-set fractions of data-efficiency (default: the experiment's own; each fraction below 1
# trains two models, about 15 min each on 2 cores, so a subset first gives the curve's shape).
set -euo pipefail

data=${1:-data/synth}
checkpoint=${2:-checkpoints/gagrasp}
shift $(( $# < 2 ? $# : 2 ))
steps=("$@")
if [[ ${#steps[@]} -eq 0 ]]; then
    steps=(refinement ood-poses lambda-sweep object-size data-efficiency params)
fi
gagrasp=${GAGRASP:-target/release/gagrasp}
fractions=()
if [[ -n ${FRACTIONS:-} ]]; then
    fractions=(--fractions "$FRACTIONS")
fi

# the comparison of the paper: GAGrasp, the SceneDiffuser-like baseline of equal size and of
# GAGrasp's default size, FFHNet-like, and the object-agnostic control
models=gagrasp,scenediffuser-small,scenediffuser-matched,ffhnet,training-grasps
common=(--data "$data" --checkpoint "$checkpoint" --split test --n 64 --seed 0
        --steps 1800 --size small --out docs/results)

for step in "${steps[@]}"; do
    case $step in
        refinement)
            "$gagrasp" experiment refinement "${common[@]}" --models "$models" ;;
        ood-poses)
            "$gagrasp" experiment ood-poses "${common[@]}" --models "$models" ;;
        lambda-sweep)
            "$gagrasp" experiment lambda-sweep "${common[@]}" --models gagrasp ;;
        object-size)
            "$gagrasp" experiment object-size "${common[@]}" --models "$models" --scales 0.25,0.5,1,2 ;;
        data-efficiency)
            "$gagrasp" experiment data-efficiency "${common[@]}" --models gagrasp,scenediffuser-small \
                "${fractions[@]}" ;;
        params)
            "$gagrasp" experiment params "${common[@]}" --models "$models" ;;
        *)
            echo "rescore: unknown step $step" >&2
            exit 2 ;;
    esac
done
