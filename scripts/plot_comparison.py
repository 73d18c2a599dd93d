#!/usr/bin/python3
"""Draws the continuum's zone shares against the DEM's.

Usage: plot_comparison.py OUTPUT_DIR

Reads the series of OUTPUT_DIR/comparison/ (dem_particles.csv, dem_fields.csv,
continuum.csv, without_segregation.csv, on one time axis) and writes,
atomically, OUTPUT_DIR/plots/comparison_shares.png: zone D's share and the
radial segregation index against rotations, from the DEM's particles and
coarse-grained fields, the continuum and the continuum with S = 0.
Needs numpy and matplotlib (Debian: python3-matplotlib).
"""

import csv
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_drum import plt, save  # noqa: E402


def zone_shares(path):
    with open(path) as handle:
        rows = list(csv.DictReader(handle))
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}


def main():
    output = sys.argv[1]
    plots = os.path.join(output, "plots")
    os.makedirs(plots, exist_ok=True)
    folder = os.path.join(output, "comparison")
    series = {name: zone_shares(os.path.join(folder, file)) for name, file in
              [("DEM, particles", "dem_particles.csv"), ("DEM, fields", "dem_fields.csv"),
               ("continuum", "continuum.csv"), ("continuum, S = 0", "without_segregation.csv")]}
    figure, (zone, index) = plt.subplots(1, 2, figsize=(10, 4))
    for (name, table), style in zip(series.items(), ["k-", "k:^", "r-o", "b--s"]):
        zone.plot(table["rotations"], 100 * table["zone_D_share"], style, label=name)
        index.plot(table["rotations"], table["radial_segregation_index"], style, label=name)
    zone.set_xlabel("rotations")
    zone.set_ylabel("zone D share [%]")
    index.set_xlabel("rotations")
    index.set_ylabel("radial segregation index")
    zone.legend(fontsize=8)
    save(figure, plots, "comparison_shares.png")


if __name__ == "__main__":
    main()
