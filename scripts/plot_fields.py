#!/usr/bin/python3
"""Draws the coarse-grained fields of a run's output folder.

Usage: plot_fields.py OUTPUT_DIR

Reads OUTPUT_DIR/fields/cross_section.h5 and the averaged profiles that the
coarse-graining stage writes (docs/coarse_graining.md) and writes, each
atomically, under OUTPUT_DIR/plots/:
  fields_cross_section.png  time-averaged solid fraction, concentrations of the
                            smallest and largest class, speed with the velocity
                            direction, shear rate and pressure over x-z
  fields_profiles.png       the averaged profiles along y and along r
Needs numpy, matplotlib and h5py (Debian: python3-matplotlib, python3-h5py).
"""

import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_drum import plt, read_csv, save  # noqa: E402


def cross_section(output, plots):
    with h5py.File(os.path.join(output, "fields", "cross_section.h5"), "r") as file:
        origin = file["grid/origin_m"][:]
        nodes = file["grid/nodes"][:]
        spacing = file.attrs["spacing_m"]
        width = file.attrs["width_m"]
        average = file["average"]
        n_classes = sum(1 for name in average if name.startswith("concentration_class_"))
        nu = average["volume_fraction"][:, 0, :]
        smallest = average["concentration_class_0"][:, 0, :]
        largest = average[f"concentration_class_{n_classes - 1}"][:, 0, :]
        velocity = average["velocity"][:, 0, :, :]
        shear_rate = average["shear_rate"][:, 0, :]
        pressure = average["pressure"][:, 0, :]
        window = (file.attrs["average_from_rotations"], file.attrs["average_to_rotations"])
    x = (origin[0] + spacing * np.arange(nodes[0])) * 1e3
    z = (origin[1] + spacing * np.arange(nodes[1])) * 1e3
    outside = nu < 0.1  # the kernel's fringe beyond the bed
    speed = np.hypot(velocity[..., 0], velocity[..., 2])
    panels = [("solid fraction nu", nu, "viridis"),
              ("c of the smallest class", smallest, "coolwarm"),
              (f"c of the largest class ({n_classes - 1})", largest, "coolwarm"),
              ("speed |u| [m/s]", speed, "magma"),
              ("shear rate [1/s]", shear_rate, "magma"),
              ("pressure [Pa]", pressure, "cividis")]
    figure, axes = plt.subplots(2, 3, figsize=(13, 8))
    for axis, (title, values, colours) in zip(axes.flat, panels):
        shown = np.ma.masked_where(outside, values)
        image = axis.pcolormesh(x, z, shown, cmap=colours, shading="auto")
        figure.colorbar(image, ax=axis, shrink=0.8)
        axis.set(title=title, xlabel="x [mm]", ylabel="z [mm]", aspect="equal")
    step = max(1, len(x) // 24)
    u = np.ma.masked_where(outside, velocity[..., 0])[::step, ::step]
    w = np.ma.masked_where(outside, velocity[..., 2])[::step, ::step]
    axes[1, 0].quiver(x[::step], z[::step], u, w, color="white", scale_units="xy", angles="xy")
    figure.suptitle(f"Coarse-grained fields, mean over y and over N_r = {window[0]:.1f} to "
                    f"{window[1]:.1f} (w = {width * 1e6:.1f} um)")
    save(figure, plots, "fields_cross_section.png")


def profiles(output, plots):
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for axis, name, label in ((axes[0], "profile_y", "y"), (axes[1], "profile_r", "r")):
        table = read_csv(os.path.join(output, "fields", f"{name}_average.csv"))
        coordinate = table[f"{label} [m]"] * 1e3
        # The kernel's fringe beyond the end walls and the surface holds
        # little solid: its means are noise.
        solid = table["solid volume per length [m^3/m]"]
        held = solid > 0.1 * solid.max()
        for key in table:
            if key.startswith("c_"):
                axis.plot(coordinate[held], table[key][held], label=key.split()[0])
        axis.set(xlabel=f"{label} [mm]", ylabel="volume concentration c_k",
                 title=f"Mean over the bed's slice at each {label}")
        twin = axis.twinx()
        twin.plot(coordinate[held], table["p [Pa]"][held], "k--", label="p")
        twin.set_ylabel("pressure p [Pa] (dashed)")
        axis.legend(fontsize=7)
    save(figure, plots, "fields_profiles.png")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    output = sys.argv[1]
    plots = os.path.join(output, "plots")
    os.makedirs(plots, exist_ok=True)
    cross_section(output, plots)
    profiles(output, plots)


if __name__ == "__main__":
    main()
