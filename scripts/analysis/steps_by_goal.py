#!/usr/bin/env python3
"""Where the steps of some episodes went, by the kind of goal the policy had chosen.

Reads the `decisions.txt` that `navlab episode ... --out DIR` writes (one line per
decision, "step N: <what>; why: ...") and charges the steps from one decision to the
next to the first one's kind: `explore` (a frontier), `region` (a belief region
approached without stopping: `go_to(cells, false, r)`), `look` (`look_at`), `target`
(cells approached to stop there) and `other` (look_around, stop). Prints the totals
and the number and size of region goals per episode.

    for ep in ...; do navlab episode EXP --baseline B --episode $ep --out dbg/$ep; done
    scripts/analysis/steps_by_goal.py dbg/*/decisions.txt
"""
import collections
import re
import statistics
import sys


def kind(text):
    if text.startswith("explore"):
        return "explore"
    if "without stopping" in text:
        return "region"
    if text.startswith("turn to look"):
        return "look"
    if "and stop there" in text:
        return "target"
    return "other"


def main(paths):
    if not paths:
        sys.exit(__doc__)
    totals = collections.Counter()
    regions_per_episode, region_sizes = [], []
    for path in paths:
        decisions = []
        with open(path) as f:
            for line in f:
                m = re.match(r"step\s+(\d+): (.*)", line)
                if not m:
                    continue
                step, text = int(m.group(1)), m.group(2)
                decisions.append((step, "end" if text.startswith("end:") else kind(text)))
                size = re.match(r"go to (\d+) cells", text)
                if size and "without stopping" in text:
                    region_sizes.append(int(size.group(1)))
        if not decisions or decisions[-1][1] != "end":
            sys.exit(f"{path}: no 'end:' line; expected a decisions.txt of navlab episode")
        for (step, k), (next_step, _) in zip(decisions, decisions[1:]):
            totals[k] += next_step - step
        regions_per_episode.append(sum(1 for _, k in decisions if k == "region"))
    steps = sum(totals.values())
    shares = ", ".join(f"{k} {v} ({100 * v / steps:.0f} %)" for k, v in totals.most_common())
    print(f"{len(paths)} episodes, {steps} steps: {shares}")
    print(
        f"region goals per episode: mean {statistics.mean(regions_per_episode):.1f}, "
        f"median {statistics.median(regions_per_episode)}"
    )
    if region_sizes:
        print(
            f"region size, cells: median {statistics.median(region_sizes)}, "
            f"mean {statistics.mean(region_sizes):.0f}"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
