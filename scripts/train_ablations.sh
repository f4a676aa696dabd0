#!/usr/bin/env bash
# The contextual mapper's three ablations (issue 10, item 2), each trained with the
# budget and settings of the shipped run's 4-round checkpoint
# (plugins/contextual_mapper/model/rounds4/contextual.toml: the same 21,000-sample
# cache of train_00..train_06, 4 priority-sampling rounds of 430 draws per house,
# batch 16, the same seeds) but one change each:
#   no_context  the context input zeroed (what the image alone gives)
#   plain_bce   plain mean BCE instead of the paper's size-normalised BCE
#   uniform     uniform instead of priority sampling
# The cache is rendered by the first run and read by the others. Each run resumes
# from its run folder's checkpoint if interrupted (run the script again).
# Usage: scripts/train_ablations.sh [NAME...]   (default: all three)
set -euo pipefail
cd "$(dirname "$0")/.."
TRAIN=${TRAIN:-target/release/contextual-train}
OUT=plugins/contextual_mapper/model/ablations
names=("$@")
[ ${#names[@]} -eq 0 ] && names=(no_context plain_bce uniform)
for name in "${names[@]}"; do
    case "$name" in
        no_context) flag=(--no-context) ;;
        plain_bce) flag=(--loss bce) ;;
        uniform) flag=(--sampling uniform) ;;
        *) echo "unknown ablation '$name' (expected no_context, plain_bce or uniform)" >&2; exit 2 ;;
    esac
    "$TRAIN" --out "$OUT" --name "$name" --cache out/cache --run-dir "out/train/$name" \
        --rounds 4 "${flag[@]}"
done
