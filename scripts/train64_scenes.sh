#!/usr/bin/env bash
# The 64 training houses of the contextual mapper's "64 houses" model (issue 10,
# item 5: layouts, not samples, are the scarce resource): 64 houses from the
# training houses' generator (scenes/generator/v2.toml) with their own seed —
# never the test houses, never the validation houses (scripts/val_scenes.sh, seed
# 2028) — plus the shipped train_07, the held-out house both models are scored on.
# Nothing here is checked in: the houses are a pure function of the seed.
# Usage: scripts/train64_scenes.sh [OUT]   (default out/scenes-64); then the
# training command in plugins/contextual_mapper/model/contextual_64.toml.
set -euo pipefail
cd "$(dirname "$0")/.."
S=${1:-out/scenes-64}
NAVLAB=${NAVLAB:-target/release/navlab}
mkdir -p "$S/train"
cp -r scenes/classes.toml scenes/affinity.toml scenes/detector.toml scenes/prior.toml \
    scenes/detectors "$S"/
"$NAVLAB" --scenes "$S" scenes generate --settings scenes/generator/v2.toml \
    --seed 2030 --count 64 --split train --prefix t64 --out "$S/train"
cp scenes/train/train_07.toml "$S/train/"
ls "$S/train" | wc -l
