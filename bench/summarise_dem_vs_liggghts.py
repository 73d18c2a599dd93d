#!/usr/bin/env python3
"""Markdown tables of dem_vs_liggghts.py result files, for docs/performance.md.

usage: summarise_dem_vs_liggghts.py RESULT.json [RESULT.json ...]

One row per bed: particle-steps per second of every run (the median where a
configuration ran more than once), the best of each code at 1 and 2 cores, the
ratios ours / LIGGGHTS and whether each counts (both codes kept every particle,
mean coordination within 5 %, kinetic energy within 10 %), with the differences.
"""
import json
import statistics
import sys


def rate(value):
    return f"{value / 1e6:.1f}"


def runs_of(result, code, key, count, split=None):
    return [m["particle_steps_per_second"] for m in result["measurements"]
            if m["code"] == code and m.get(key) == count and "error" not in m
            and (split is None or m.get("split") == split)]


def cell(values):
    if not values:
        return "-"
    text = "/".join(rate(v) for v in values)
    return text if len(values) == 1 else f"{text} (median {rate(statistics.median(values))})"


def bed_name(result):
    start = result["start"]
    bed = "flowing" if "flowing" in str(start) else "settled"
    return f"{bed}, alpha = {result['scene']['alpha']:g}, N = {result['scene']['n']:,}"


def main(files):
    print("| bed | ours, 1 thread | LIGGGHTS, 1 rank | ours, 2 threads | LIGGGHTS, 2 ranks "
          "along y / along x | ratio, 1 core | ratio, 2 cores |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    checks = []
    for name in files:
        with open(name) as f:
            result = json.load(f)
        ratio = {r["dem_threads"]: r for r in result["ratios"]}

        def ratio_cell(threads):
            r = ratio.get(threads)
            if not r:
                return "-"
            return f"{r['ratio']:.2f}" + ("" if r["counts"] else " (does not count)")

        print(f"| {bed_name(result)} | {cell(runs_of(result, 'dem', 'threads', 1))} "
              f"| {cell(runs_of(result, 'liggghts', 'ranks', 1))} "
              f"| {cell(runs_of(result, 'dem', 'threads', 2))} "
              f"| {cell(runs_of(result, 'liggghts', 'ranks', 2, 'y'))} / "
              f"{cell(runs_of(result, 'liggghts', 'ranks', 2, 'x'))} "
              f"| {ratio_cell(1)} | {ratio_cell(2)} |")
        for threads, r in sorted(ratio.items()):
            c = r["checks"]
            checks.append(f"| {bed_name(result)} | {threads} "
                          f"| {c['coordination_difference']:.3f} "
                          f"| {c.get('final_coordination_difference', float('nan')):.3f} "
                          f"| {c['kinetic_energy_difference']:.4f} "
                          f"| {c['dem_kept_every_particle'] and c['liggghts_kept_every_particle']} |")
    print("\nParticle-steps per second in millions; each figure one run.\n")
    print("| bed | cores | mean coordination, relative difference | final coordination | "
          "kinetic energy | both kept every particle |")
    print("| --- | --- | --- | --- | --- | --- |")
    print("\n".join(checks))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
