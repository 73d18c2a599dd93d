#!/usr/bin/env python3
"""The continuum stage's zone shares against mesh refinement and time step,
with its wall time: which resolution keeps zone D's share within 0.5
percentage points of the twice-refined mesh, and what it costs.

Runs `run_case CASE --mode continuum` on the fields of a finished run
(--from) or on the analytic flowing layer (no --from), once per
(refinements, time step), and writes a JSON file and a Markdown table.
"""

import argparse
import csv
import json
import pathlib
import subprocess
import sys


def run(build, case, preset, source, refinements, time_step, rotations, extra, output):
    command = [str(build / "apps" / "run_case"), str(case), "--mode", "continuum",
               "--preset", preset, "--quiet", "--output", str(output), "--overwrite",
               "--set", f"Continuum/Mesh refinements={refinements}",
               "--set", f"Continuum/Time step={time_step}",
               "--set", f"Continuum/Rotations={rotations}",
               "--set", "Continuum/Output interval=1"]
    if source:
        command += ["--from", str(source)]
    else:
        command += ["--set", "Continuum/Kinematics=flowing layer",
                    "--set", "Continuum/Initial mixture=uniform"]
    for assignment in extra:
        command += ["--set", assignment]
    subprocess.run(command, check=True)
    summary = json.loads((output / "summary.json").read_text())["continuum"]
    with open(output / "continuum" / "zone_shares.csv") as table:
        rows = list(csv.DictReader(table))
    return {"refinements": refinements, "time_step_periods": time_step,
            "cells": summary["cells"], "dofs_per_class": summary["dofs_per_class"],
            "wall_seconds": summary["wall_seconds"],
            "newton_iterations": summary["newton_iterations"],
            "zone_D": [float(r["zone_D_share"]) for r in rows],
            "radial_index": [float(r["radial_segregation_index"]) for r in rows]}


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("case", type=pathlib.Path)
    parser.add_argument("--from", dest="source", type=pathlib.Path)
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--build-dir", type=pathlib.Path, default=pathlib.Path("build"))
    parser.add_argument("--refinements", type=int, nargs="+", default=[2, 3, 4, 5])
    parser.add_argument("--time-steps", type=float, nargs="+", default=[0.01])
    parser.add_argument("--rotations", type=float, default=4)
    parser.add_argument("--set", dest="extra", action="append", default=[])
    parser.add_argument("--workdir", type=pathlib.Path, default=pathlib.Path("continuum_resolution"))
    parser.add_argument("--output", type=pathlib.Path, default=pathlib.Path("continuum_resolution.json"))
    arguments = parser.parse_args()

    results = []
    for time_step in arguments.time_steps:
        for refinements in arguments.refinements:
            folder = arguments.workdir / f"r{refinements}_dt{time_step}"
            results.append(run(arguments.build_dir, arguments.case, arguments.preset,
                               arguments.source, refinements, time_step, arguments.rotations,
                               arguments.extra, folder))
            print(json.dumps({k: v for k, v in results[-1].items()
                              if k not in ("zone_D", "radial_index")}), file=sys.stderr)
    arguments.output.write_text(json.dumps(results, indent=1) + "\n")

    # Each run against the finest mesh at its time step and against the
    # smallest time step at its mesh: the largest difference of zone D's
    # share over the rotations, in percentage points.
    def distance(a, b):
        return 100 * max(abs(x - y) for x, y in zip(a["zone_D"], b["zone_D"]))

    print("| refinements | cells | dt [periods] | wall [s] | s per rotation | Newton per step "
          "| zone D at the end [%] | vs once-refined mesh [pp] | vs finest mesh [pp] "
          "| vs smallest dt [pp] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in results:
        same_dt = [s for s in results if s["time_step_periods"] == r["time_step_periods"]]
        finest = max(same_dt, key=lambda s: s["refinements"])
        finer = [s for s in same_dt if s["refinements"] == r["refinements"] + 1]
        smallest = min((s for s in results if s["refinements"] == r["refinements"]),
                       key=lambda s: s["time_step_periods"])
        steps = arguments.rotations / r["time_step_periods"]
        print(f"| {r['refinements']} | {r['cells']} | {r['time_step_periods']} | "
              f"{r['wall_seconds']:.1f} | {r['wall_seconds'] / arguments.rotations:.2f} | "
              f"{r['newton_iterations'] / steps:.1f} | {100 * r['zone_D'][-1]:.2f} | "
              f"{distance(r, finer[0]) if finer else float('nan'):.2f} | "
              f"{distance(r, finest):.2f} | {distance(r, smallest):.2f} |")


if __name__ == "__main__":
    main()
