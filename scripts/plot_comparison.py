#!/usr/bin/python3
"""Draws the continuum's zone shares against the DEM's.

Usage: plot_comparison.py OUTPUT_DIR

Reads the series of OUTPUT_DIR/comparison/ (dem_particles.csv, dem_fields.csv,
continuum.csv, without_segregation.csv, on one time axis) and writes,
atomically, OUTPUT_DIR/plots/comparison_shares.png: zone D's share and the
radial segregation index against rotations, from the DEM's particles and
coarse-grained fields, the continuum and the continuum with S = 0. Where the continuum compared its
fields with the DEM's (continuum/field_differences.csv, fields_on_grid.h5), also
OUTPUT_DIR/plots/comparison_maps.png (the local mean diameter sum_k c_k d_k of
the coarse-grained DEM and of the continuum side by side, and their
difference, at the first, middle and last compared snapshot) and
OUTPUT_DIR/plots/comparison_field_differences.png (each class's rms
difference against rotations).
Needs numpy, matplotlib and h5py (Debian: python3-matplotlib, python3-h5py).
"""

import csv
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_drum import h5py, plt, save  # noqa: E402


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
    if os.path.exists(os.path.join(output, "continuum", "fields_on_grid.h5")):
        draw_maps(output, plots)


def mean_diameter(group, diameters, mask=None):
    """sum_k c_k d_k on the (z, x) nodes of a cross-section group."""
    d = sum(group[f"concentration_class_{k}"][:, 0, :] * size for k, size in enumerate(diameters))
    return d if mask is None else np.where(mask, d, np.nan)


def draw_maps(output, plots):
    dem = h5py.File(os.path.join(output, "fields", "cross_section.h5"), "r")
    continuum = h5py.File(os.path.join(output, "continuum", "fields_on_grid.h5"), "r")
    diameters = continuum["diameters_m"][:]
    spacing = dem.attrs["spacing_m"]
    x0, z0 = dem["grid/origin_m"][:]
    by_rotations = {round(float(group.attrs["rotations"]), 6): group for name, group in dem.items()
                    if name.startswith("snapshot_")}
    compared = sorted((group for name, group in continuum.items() if name.startswith("snapshot_")),
                      key=lambda group: group.attrs["rotations"])
    chosen = [compared[0], compared[len(compared) // 2], compared[-1]]
    figure, axes = plt.subplots(len(chosen), 3, figsize=(12, 3.4 * len(chosen)), squeeze=False)
    for row, group in zip(axes, chosen):
        rotations = float(group.attrs["rotations"])
        target = by_rotations[round(rotations, 6)]
        solid = target["volume_fraction"][:, 0, :]
        inside = np.isfinite(group["concentration_class_0"][:, 0, :])
        pictures = [("DEM, coarse-grained", mean_diameter(target, diameters, inside)),
                    ("continuum", mean_diameter(group, diameters))]
        nz, nx = solid.shape
        extent = 1e3 * np.array([x0, x0 + (nx - 1) * spacing, z0, z0 + (nz - 1) * spacing])
        # Framed on the bed, a few nodes around it.
        columns, rows = np.nonzero(inside.any(axis=0))[0], np.nonzero(inside.any(axis=1))[0]
        frame = 1e3 * np.array([x0 + (columns[0] - 3) * spacing, x0 + (columns[-1] + 3) * spacing,
                                z0 + (rows[0] - 3) * spacing, z0 + (rows[-1] + 3) * spacing])
        for axis, (name, picture) in zip(row[:2], pictures):
            image = axis.imshow(1e6 * picture, origin="lower", extent=extent, cmap="viridis",
                                vmin=1e6 * min(diameters), vmax=1e6 * max(diameters))
            axis.set_title(f"{name}, N_r = {rotations:.2f}", fontsize=9)
            axis.set_xlim(frame[:2])
            axis.set_ylim(frame[2:])
            axis.set_xlabel("x [mm]")
            axis.set_ylabel("z [mm]")
        figure.colorbar(image, ax=row[1], label="local mean diameter [um]")
        difference = pictures[1][1] - pictures[0][1]
        # A quarter of the diameters' range either way.
        limit = 0.25e6 * (max(diameters) - min(diameters))
        image = row[2].imshow(1e6 * difference, origin="lower", extent=extent, cmap="RdBu_r",
                              vmin=-limit, vmax=limit)
        row[2].contour(np.linspace(extent[0], extent[1], solid.shape[1]),
                       np.linspace(extent[2], extent[3], solid.shape[0]), solid, [0.3],
                       colors="k", linewidths=0.5)
        row[2].set_title("continuum - DEM", fontsize=9)
        row[2].set_xlim(frame[:2])
        row[2].set_ylim(frame[2:])
        figure.colorbar(image, ax=row[2], label="[um]")
    save(figure, plots, "comparison_maps.png")

    with open(os.path.join(output, "continuum", "field_differences.csv")) as handle:
        rows = list(csv.DictReader(handle))
    figure, axis = plt.subplots(figsize=(6, 4))
    for k in sorted({int(row["size_class"]) for row in rows}):
        mine = [row for row in rows if int(row["size_class"]) == k]
        axis.plot([float(row["rotations"]) for row in mine],
                  [float(row["rms_difference"]) for row in mine], "-o", markersize=3,
                  label=f"class {k}, d = {1e6 * diameters[k]:.3g} um")
    axis.set_xlabel("rotations")
    axis.set_ylabel("rms of c_k(continuum) - c_k(DEM) over the bed")
    axis.legend(fontsize=8)
    save(figure, plots, "comparison_field_differences.png")


if __name__ == "__main__":
    main()
