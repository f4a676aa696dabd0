#!/usr/bin/env python3
"""Paired differences between baselines whose records come from different runs.

`navlab run` and `navlab report` pair the baselines of one run. When a row was run
on its own (a model that did not exist yet when the others ran, say), this pairs the
records of several `episodes.jsonl` files by episode id: success and SPL per
baseline and group, and each baseline's mean difference against `--reference` over
the episodes both ran, with a 95 % percentile-bootstrap interval (resampling
episodes, as `eval::stats` does; the random draws differ from navlab's, so the
bounds can differ from a one-run report's in the last digit).

    scripts/analysis/paired.py out/a/episodes.jsonl out/b/episodes.jsonl \
        --reference "Neural SLAM + FBE" [--group small] [--resamples 2000]
"""
import argparse
import collections
import json
import random
import sys


def load(paths):
    recs = collections.defaultdict(dict)  # baseline -> episode -> record
    for path in paths:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                if not line.strip():
                    continue
                try:
                    r = json.loads(line)
                except json.JSONDecodeError as e:
                    sys.exit(f"{path}:{n}: not a JSON record ({e})")
                b, ep = r["baseline"], r["episode"]
                if ep in recs[b]:
                    sys.exit(f"{path}:{n}: a second record of {b!r} / {ep!r}")
                recs[b][ep] = r
    return recs


def quantile(xs, p):
    """The p-quantile of sorted xs, interpolated at h = (len - 1)·p (eval::stats's rule)."""
    h = (len(xs) - 1) * p
    i = int(h)
    j = min(i + 1, len(xs) - 1)
    return xs[i] + (h - i) * (xs[j] - xs[i])


def interval(diffs, resamples, rng):
    m = len(diffs)
    means = sorted(sum(rng.choice(diffs) for _ in range(m)) / m for _ in range(resamples))
    return quantile(means, 0.025), quantile(means, 0.975)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--reference", required=True)
    ap.add_argument("--group", action="append", help="only these groups (repeatable)")
    ap.add_argument("--resamples", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    recs = load(a.files)
    if a.reference not in recs:
        sys.exit(f"no records of the reference {a.reference!r}; baselines: {sorted(recs)}")
    groups = sorted({r["group"] for rs in recs.values() for r in rs.values()})
    if a.group:
        groups = [g for g in groups if g in a.group]
    ref = recs[a.reference]
    print("| baseline | group | n | success | SPL | Δ success [95 %] | Δ SPL [95 %] |")
    print("|---|---|---:|---:|---:|---|---|")
    for g in groups:
        for b, rs in recs.items():
            eps = sorted(e for e, r in rs.items() if r["group"] == g)
            if not eps:
                continue
            s = sum(rs[e]["success"] for e in eps) / len(eps)
            spl = sum(rs[e]["spl"] for e in eps) / len(eps)
            cells = []
            both = [e for e in eps if e in ref]
            if b != a.reference and both:
                for key in ("success", "spl"):
                    d = [float(rs[e][key]) - float(ref[e][key]) for e in both]
                    rng = random.Random(a.seed)
                    lo, hi = interval(d, a.resamples, rng)
                    cells.append(f"{sum(d) / len(d):+.3f} [{lo:+.3f}, {hi:+.3f}] (n {len(d)})")
            else:
                cells = ["—", "—"]
            print(f"| {b} | {g} | {len(eps)} | {s:.3f} | {spl:.3f} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
