#!/usr/bin/python3
"""Compares the coarse-grained stress profiles with the DEM's binned ones.

Usage: compare_stress_profiles.py DEM_RUN FIELDS_RUN

DEM_RUN holds stress_yy_profile.csv and stress_rr_profile.csv (the DEM
stage's virial sums per bin over the bin's bed volume, V = sum V_i / 0.6);
FIELDS_RUN holds fields/profile_{y,r}_average.csv of the coarse-graining
stage run on DEM_RUN's snapshots (--mode fit --from DEM_RUN). Prints a
Markdown table per profile: each DEM bin beside the solid-weighted mean of
the coarse-grained profile over the same bin.
"""

import json
import os
import sys

import numpy as np


def table(path):
    return np.genfromtxt(path, delimiter=",", skip_header=1)


def bin_mean(coordinate, weight, values, centre, half_width):
    inside = (np.abs(coordinate - centre) <= half_width) & (weight > 0)
    if not inside.any():
        return float("nan")
    return np.sum(weight[inside] * values[inside]) / np.sum(weight[inside])


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    dem_run, fields_run = sys.argv[1:]
    drum = json.load(open(os.path.join(dem_run, "summary.json")))["dem"]["drum"]
    fields = json.load(open(os.path.join(fields_run, "summary.json")))["coarse_graining"]
    half_length, radius = drum["length_m"] / 2, drum["diameter_m"] / 2

    profile = table(os.path.join(fields_run, "fields", "profile_y_average.csv"))
    stress = profile[:, -12:-3]  # the nine components before p, shear rate, T
    dem = table(os.path.join(dem_run, "stress_yy_profile.csv"))
    width = dem[1, 0] - dem[0, 0]
    print("| y/L | DEM sigma_yy [Pa] | coarse-grained [Pa] |\n| --- | --- | --- |")
    for centre, value, _ in dem:
        mean = bin_mean(profile[:, 0] / half_length, profile[:, 1], stress[:, 4], centre, width / 2)
        print(f"| {centre:.2f} | {value:.3f} | {mean:.3f} |")

    profile = table(os.path.join(fields_run, "fields", "profile_r_average.csv"))
    stress = profile[:, -12:-3]
    nx, nz = fields["r_axis_direction_xz"]
    sigma_rr = nx * nx * stress[:, 0] + nx * nz * (stress[:, 2] + stress[:, 6]) + nz * nz * stress[:, 8]
    dem = table(os.path.join(dem_run, "stress_rr_profile.csv"))
    width = dem[1, 0] - dem[0, 0]
    print("\n| r/R_c | DEM sigma_rr [Pa] | coarse-grained [Pa] |\n| --- | --- | --- |")
    for centre, value, _ in dem:
        if np.isnan(value):
            continue
        mean = bin_mean(profile[:, 0] / radius, profile[:, 1], sigma_rr, centre, width / 2)
        print(f"| {centre:.3f} | {value:.3f} | {mean:.3f} |")


if __name__ == "__main__":
    main()
