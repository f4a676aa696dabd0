#!/usr/bin/env bash
# Validation houses for choosing settings of the learned mapper's goal policy:
# COUNT (default 4) houses from the training houses' generator
# (scenes/generator/v2.toml) with their own seed — never trained on
# (contextual-train uses train_00..train_06), never the test houses — and their
# episode sets: `train` (25 big + 25 small per house), `small` (its small-object
# episodes, same ids) and `small_new` (the small-object episodes of the houses after
# the first 8: val_08 on). A larger COUNT gives the same first houses and episodes.
# Usage: [COUNT=N] scripts/val_scenes.sh [OUT]   (default out/val-scenes); then
#   navlab --scenes OUT run scripts/experiments/val_tuning.rhai --out out/val_tuning
set -euo pipefail
cd "$(dirname "$0")/.."
V=${1:-out/val-scenes}
COUNT=${COUNT:-4}
NAVLAB=${NAVLAB:-target/debug/navlab}
mkdir -p "$V"
cp -r scenes/classes.toml scenes/affinity.toml scenes/detector.toml scenes/prior.toml \
    scenes/detectors "$V"/
"$NAVLAB" --scenes "$V" scenes generate --settings scenes/generator/v2.toml \
    --seed 2028 --count "$COUNT" --split train --prefix val --out "$V/train"
"$NAVLAB" --scenes "$V" episodes generate --split train --per-group 25 --seed 2029
# The small-object subset: the set's header under a new name, then its small episodes.
python3 - "$V/episodes/train.toml" "$V/episodes" <<'PY'
import re, sys
head, *episodes = open(sys.argv[1]).read().split("[[episode]]")
small = ["[[episode]]" + e for e in episodes if 'group = "small"' in e]
new = [e for e in small if int(re.search(r'scene = "val_(\d+)"', e).group(1)) >= 8]
for name, subset in (("small", small), ("small_new", new)):
    path = f"{sys.argv[2]}/{name}.toml"
    open(path, "w").write(head.replace('name = "train"', f'name = "{name}"', 1) + "".join(subset))
    print(f"wrote {path}: {len(subset)} small-object episodes")
PY
