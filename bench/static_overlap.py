#!/usr/bin/python3
"""The rigidity of a contact law in the drum: the overlaps of a settled bed's
contacts over d_min, from a particle snapshot (snapshots/rotation_0_0.h5,
written as the drum starts to turn), beside the estimates that bound them.

Overlap of a pair: r_i + r_j - |x_i - x_j|; of a wall contact: r_i minus the
length of its branch (centre to contact point). Reported for every contact
and for those in the bottom of the bed (contact points in the lowest tenth of
the bed's height), as mean, 99th percentile and largest.

Estimates for the linear law, k_n the normal stiffness: the seed's criterion,
a sphere of d_min under its own weight, m(d_min) g / k_n; and the bottom of
the bed, where the pressure is rho phi g h (phi = 0.6, h the bed's height
from the snapshot), a contact of two spheres of diameter d carrying about
P d^2: P d^2 / k_n for d = d_min and for d = d_max (the large spheres
segregate to the wall, at the bottom).

  bench/static_overlap.py RUN_FOLDER [RUN_FOLDER ...] [--json FILE]
"""

import argparse
import json
import math
import pathlib

import h5py
import numpy

G = 9.81
BULK_SOLID_FRACTION = 0.6


def statistics(values):
    if len(values) == 0:
        return {"count": 0}
    return {"count": int(len(values)), "mean": float(numpy.mean(values)),
            "p99": float(numpy.percentile(values, 99)), "largest": float(numpy.max(values))}


def dem_parameter(folder, name):
    """A DEM/ value of the run's parameters.prm (a run still going has no
    summary.json yet)."""
    section = []
    for line in (folder / "parameters.prm").read_text().splitlines():
        words = line.split()
        if words[:1] == ["subsection"]:
            section.append(" ".join(words[1:]))
        elif words[:1] == ["end"]:
            section.pop()
        elif section == ["DEM"] and line.strip().startswith(f"set {name} "):
            return float(line.split("=", 1)[1])
    raise KeyError(f"DEM/{name} not in {folder / 'parameters.prm'}")


def analyse(folder):
    k_n = dem_parameter(folder, "Normal stiffness")
    density = dem_parameter(folder, "Density")
    diameters = numpy.genfromtxt(folder / "sample_distribution.csv", delimiter=",",
                                 skip_header=1, usecols=0)
    d_min, d_max = float(diameters.min()), float(diameters.max())
    with h5py.File(folder / "snapshots" / "rotation_0_0.h5", "r") as snapshot:
        position = snapshot["particles/position"][:]
        radius = snapshot["particles/radius"][:]
        index = snapshot["particles/index"][:]
        first = snapshot["contacts/first"][:]
        second = snapshot["contacts/second"][:]
        point = snapshot["contacts/point"][:]
        branch = snapshot["contacts/branch"][:]
        rotations = float(snapshot.attrs["rotations"])
    row = {int(i): n for n, i in enumerate(index)}
    i = numpy.array([row[int(p)] for p in first])
    wall = second < 0
    j = numpy.array([row[int(p)] if p >= 0 else 0 for p in second])
    distance = numpy.linalg.norm(position[i] - position[j], axis=1)
    overlap = numpy.where(wall, radius[i] - numpy.linalg.norm(branch, axis=1),
                          radius[i] + radius[j] - distance) / d_min
    z = point[:, 2]
    bottom = z < z.min() + 0.1 * (position[:, 2].max() - z.min())
    height = position[:, 2].max() + radius.max() - (position[:, 2].min() - radius.max())
    pressure = density * BULK_SOLID_FRACTION * G * height
    weight = density * math.pi / 6 * d_min ** 3 * G
    return {"run": str(folder), "rotations": rotations, "normal_stiffness": k_n,
            "d_min_m": d_min, "d_max_m": d_max, "bed_height_m": height,
            "bottom_pressure_Pa": pressure,
            "overlap_over_d_min": {"all": statistics(overlap),
                                   "bottom": statistics(overlap[bottom]),
                                   "bottom_walls": statistics(overlap[bottom & wall]),
                                   "bottom_pairs": statistics(overlap[bottom & ~wall])},
            "estimates_over_d_min": {"own_weight_d_min": weight / k_n / d_min,
                                     "bottom_d_min_pair": pressure * d_min ** 2 / k_n / d_min,
                                     "bottom_d_max_pair": pressure * d_max ** 2 / k_n / d_min}}


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=pathlib.Path, nargs="+")
    parser.add_argument("--json", type=pathlib.Path)
    arguments = parser.parse_args()
    results = [analyse(folder) for folder in arguments.runs]
    print("| run | k_n [N/m] | bed height [mm] | all: mean / p99 / largest | bottom: mean / p99 / "
          "largest | estimates: own weight / P d_min^2 / P d_max^2 |")
    print("| --- | --- | --- | --- | --- | --- |")
    for r in results:
        o, e = r["overlap_over_d_min"], r["estimates_over_d_min"]
        cell = lambda s: f"{s['mean']:.2g} / {s['p99']:.2g} / {s['largest']:.2g}"
        print(f"| {r['run']} | {r['normal_stiffness']:g} | {1e3 * r['bed_height_m']:.2f} | "
              f"{cell(o['all'])} | {cell(o['bottom'])} | {e['own_weight_d_min']:.2g} / "
              f"{e['bottom_d_min_pair']:.2g} / {e['bottom_d_max_pair']:.2g} |")
    if arguments.json:
        arguments.json.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
