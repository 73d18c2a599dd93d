#!/usr/bin/python3
"""The continuum route against the DEM as a whole: a fit run (`run_case
--mode fit --from SHORT_DEM`, its continuum run for as many rotations as the
long DEM) against the long DEM run of the same case, seed and law, whose
start the short one is.

Prints, for the fit's continuum and its S = 0 twin, zone D's error (means over
the quarter rotation before each of --at, the largest, in percentage points)
and the radial index curve's rms difference relative to the long DEM's; the
short DEM's own difference from the long one's start (0 when it is that
start); and the route's cost beside the long DEM's: the long run's wall time
scaled to the short run's rotations, plus the fit run's.

usage: continuum_route.py LONG_DEM SHORT_DEM FIT [--at 5 10 20]
"""

import argparse
import csv
import json
import pathlib

import speed_accuracy as study


def comparison_series(fit, name):
    with open(fit / "comparison" / f"{name}.csv") as table:
        rows = list(csv.DictReader(table))
    return {"rotations": [float(r["rotations"]) for r in rows],
            "zone_D": [float(r["zone_D_share"]) for r in rows],
            "radial_index": [float(r["radial_segregation_index"]) for r in rows]}


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("long_dem", type=pathlib.Path)
    parser.add_argument("short_dem", type=pathlib.Path)
    parser.add_argument("fit", type=pathlib.Path)
    parser.add_argument("--at", type=float, nargs="+", default=[5, 10, 20])
    a = parser.parse_args()

    long_run = study.read_dem_series(a.long_dem)
    short_run = study.read_dem_series(a.short_dem)
    long_summary = json.loads((a.long_dem / "summary.json").read_text())["dem"]
    short_summary = json.loads((a.short_dem / "summary.json").read_text())["dem"]
    fit_summary = json.loads((a.fit / "summary.json").read_text())
    start = study.errors_against(short_run, long_run, [1, 2, short_summary["rotations"]])
    print(f"short DEM against the long one's start: {start['zone_error_pp']:.3f} pp")
    for name in ("continuum", "without_segregation"):
        errors = study.errors_against(comparison_series(a.fit, name), long_run, a.at)
        print(f"{name}: zone D {errors['zone_errors_pp']['zone_D']:.2f} pp, radial index "
              f"relative rms {errors['radial_index_relative_rms']:.2f}")
    short_cost = long_summary["wall_seconds"] * short_summary["rotations"] / long_summary["rotations"]
    route = short_cost + fit_summary["wall_seconds"]
    print(f"cost: long DEM {long_summary['wall_seconds']:.0f} s; route {short_cost:.0f} + "
          f"{fit_summary['wall_seconds']:.0f} s = {route:.0f} s, "
          f"{long_summary['wall_seconds'] / route:.1f}x faster (wall times of the summaries)")


if __name__ == "__main__":
    main()
