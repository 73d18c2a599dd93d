#!/usr/bin/python3
"""Draws the seed paper's figures from a drum run's output folder.

Usage: plot_drum.py OUTPUT_DIR

Reads the files run_case --mode dem writes (docs/output_format.md) and writes
one PNG per figure under OUTPUT_DIR/plots/, each atomically (a temporary file,
then a rename). The seed's figure each one corresponds to is in its title.
Needs numpy, matplotlib and h5py (Debian: python3-matplotlib, python3-h5py).
"""

import glob
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.patches import Circle, Patch  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    """Columns of a CSV whose first line is '# name [unit], ...', by name."""
    with open(path) as handle:
        names = [name.strip() for name in handle.readline().lstrip("#").split(",")]
    data = np.atleast_2d(np.genfromtxt(path, delimiter=",", skip_header=1))
    return {name: data[:, k] for k, name in enumerate(names) if k < data.shape[1]}


def save(figure, folder, name):
    path = os.path.join(folder, name)
    temporary = path + ".tmp.png"
    figure.tight_layout()
    figure.savefig(temporary, dpi=120)
    plt.close(figure)
    os.replace(temporary, path)


def sample_distribution(output, plots):
    table = read_csv(os.path.join(output, "sample_distribution.csv"))
    figure, axes = plt.subplots(figsize=(5, 4))
    d = table["diameter_m"] * 1e6
    axes.step(d, table["cumulative_volume_fraction"], where="post", label="sample")
    axes.plot(d, table["cumulative_volume_fraction_continuous"], "k--",
              label="eq. 4, continuous")
    axes.plot(d, table["cumulative_volume_fraction_eq4"], "o", mfc="none",
              label="eq. 4, discrete")
    axes.set(xlabel="d [um]", ylabel="cumulative volume fraction",
             title="Size distribution (seed Fig. 2)")
    axes.legend()
    save(figure, plots, "sample_distribution.png")


def time_series(output, plots):
    series = read_csv(os.path.join(output, "observables.csv"))
    n_r = series["rotations [1]"]

    figure, axes = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    axes[0].plot(n_r, series["beta from vertical [deg]"], label="from the vertical (seed)")
    axes[0].plot(n_r, series["beta from horizontal [deg]"], label="from the horizontal")
    axes[0].axhspan(40.75 - 1.75, 40.75 + 1.75, color="0.85", label="seed 40.75 +- 1.75")
    axes[0].set(ylabel="beta [deg]", title="Dynamic slope angle (seed Fig. 4)")
    axes[0].legend(fontsize=8)
    axes[1].plot(n_r, series["surface rms deviation [d_max]"], label="rms, fitted part")
    axes[1].plot(n_r, series["surface largest deviation [d_max]"], label="largest")
    axes[1].set(xlabel="N_r", ylabel="surface - line [d_max]")
    axes[1].legend(fontsize=8)
    save(figure, plots, "slope.png")

    figure, axes = plt.subplots(figsize=(6, 4))
    axes.plot(n_r, 100 * series["active share n+ [1]"], label="active n+")
    axes.plot(n_r, 100 * series["passive share n- [1]"], label="passive n-")
    for seed in (37.5, 62.5):
        axes.axhline(seed, color="k", ls=":")
    axes.set(xlabel="N_r", ylabel="n [%]", title="Active and passive regions (seed Fig. 7)")
    axes.legend()
    save(figure, plots, "active_passive.png")

    figure, axes = plt.subplots(1, 2, figsize=(10, 4))
    for zone in "ABC":
        axes[0].plot(n_r, 100 * series[f"zone {zone} [1]"], label=f"zone {zone}")
    axes[0].set(xlabel="N_r", ylabel="n^a [%]", title="Axial zones (seed Fig. 9)")
    axes[0].legend()
    axes[1].plot(n_r, 100 * series["zone D [1]"])
    axes[1].axhline(52, color="k", ls=":", label="seed's start, 52 %")
    axes[1].set(xlabel="N_r", ylabel="n^r [%]", title="Radial zone D (seed Fig. 10)")
    axes[1].legend()
    save(figure, plots, "zones.png")

    figure, axes = plt.subplots(figsize=(6, 4))
    for name in ("Lacey index [1]", "relative standard deviation [1]",
                 "Danckwerts intensity [1]", "radial segregation index [1]"):
        axes.plot(n_r, series[name], label=name.replace(" [1]", ""))
    cell = series["mixing cell size [m]"][0] * 1e6
    particles = np.nanmean(series["particles per mixing cell [1]"])
    axes.set(xlabel="N_r", ylabel="index",
             title=f"Mixing indices (cells {cell:.0f} um, {particles:.0f} particles)")
    axes.legend(fontsize=8)
    save(figure, plots, "mixing_indices.png")


def trajectories(output, plots):
    table = read_csv(os.path.join(output, "trajectories.csv"))
    figure, axes = plt.subplots(1, 3, figsize=(13, 4.5))
    views = (("x [m]", "z [m]", "X-Z"), ("y [m]", "z [m]", "Z-Y"), ("x [m]", "y [m]", "X-Y"))
    n_r = table["rotations [1]"]
    for particle in np.unique(table["particle"]):
        rows = table["particle"] == particle
        marker = "o" if table["size class"][rows][0] == 0 else "s"
        for axes_k, (a, b, _) in zip(axes, views):
            axes_k.plot(1e6 * table[a][rows], 1e6 * table[b][rows], color="0.75", lw=0.5)
            points = axes_k.scatter(1e6 * table[a][rows], 1e6 * table[b][rows], c=n_r[rows],
                                    s=6, marker=marker, cmap="viridis")
    for axes_k, (a, b, view) in zip(axes, views):
        axes_k.set(xlabel=a.replace("[m]", "[um]"), ylabel=b.replace("[m]", "[um]"),
                   title=f"{view} (o small, s large)")
        axes_k.set_aspect("equal", adjustable="datalim")
    figure.colorbar(points, ax=axes, label="N_r")
    figure.suptitle("Trajectories (seed Fig. 6)")
    figure.savefig(os.path.join(plots, "trajectories.tmp.png"), dpi=120)
    plt.close(figure)
    os.replace(os.path.join(plots, "trajectories.tmp.png"),
               os.path.join(plots, "trajectories.png"))


def velocity_fields(output, plots):
    with h5py.File(os.path.join(output, "velocity_fields.h5"), "r") as fields:
        for plane, first, (u, w), title in (("xz", "x", (0, 2), "X-Z (seed Fig. 4)"),
                                            ("yz", "y", (1, 2), "Y-Z, |x| < bin (seed Fig. 5)")):
            velocity = fields[f"{plane}/velocity"][()]
            a = 1e6 * fields[f"{plane}/{first}"][()]
            z = 1e6 * fields[f"{plane}/z"][()]
            figure, axes = plt.subplots(figsize=(6, 5))
            colour = np.abs(velocity[:, :, 1]) if plane == "yz" else \
                np.linalg.norm(velocity, axis=2)
            mesh = axes.pcolormesh(a, z, colour, shading="nearest", cmap="viridis")
            axes.quiver(a, z, velocity[:, :, u], velocity[:, :, w], color="w")
            figure.colorbar(mesh, label="|v_y| [m/s]" if plane == "yz" else "|v| [m/s]")
            axes.set(xlabel=f"{first} [um]", ylabel="z [um]", title=f"Mean velocity, {title}")
            axes.set_aspect("equal")
            save(figure, plots, f"velocity_{plane}.png")


def forces(output, plots):
    table = read_csv(os.path.join(output, "forces_by_diameter.csv"))
    d = 1e6 * table["diameter [m]"]
    for name, components, title in (
            ("forces.png", ("f_x", "f_z", "f_r"), "Forces on particles (seed Fig. 11)"),
            ("forces_axial.png", ("f_y left", "f_y right"), "Axial force (seed Fig. 13)")):
        figure, axes = plt.subplots(figsize=(6, 4))
        for k, component in enumerate(components):
            axes.errorbar(d + 0.6 * k, table[f"{component} mean [N]"],
                          yerr=table[f"{component} deviation [N]"], fmt="o", capsize=3,
                          label=component)
        axes.axhline(0, color="k", lw=0.5)
        axes.set(xlabel="d [um]", ylabel="time-averaged force [N]", title=title)
        axes.legend()
        save(figure, plots, name)


def stress_profiles(output, plots):
    figure, axes = plt.subplots(1, 2, figsize=(10, 4))
    for axes_k, name, label, title in (
            (axes[0], "stress_yy_profile.csv", "y/L", "<sigma_yy>(y/L) (seed Fig. 12)"),
            (axes[1], "stress_rr_profile.csv", "r/R_c", "<sigma_rr>(r/R_c) (seed Fig. 12b)")):
        table = read_csv(os.path.join(output, name))
        keys = list(table)
        axes_k.plot(table[keys[0]], table[keys[1]], "o-")
        axes_k.set(xlabel=label, ylabel="stress [Pa], compression positive", title=title)
    save(figure, plots, "stress_profiles.png")


def particle_snapshot(path):
    """Positions, size classes and N_r of a particle snapshot."""
    with h5py.File(path, "r") as snapshot:
        return (snapshot["particles/position"][()], snapshot["particles/radius"][()],
                snapshot["particles/size_class"][()], float(snapshot.attrs["rotations"]))


def bed_snapshots(output):
    """The first snapshot (N_r = 0) and the last one (particles.h5 at the end
    of the rotation, else the latest snapshot), or None where there is none."""
    paths = glob.glob(os.path.join(output, "snapshots", "rotation_*.h5"))
    snapshots = sorted((particle_snapshot(path) for path in paths), key=lambda s: s[3])
    end = os.path.join(output, "particles.h5")
    last = particle_snapshot(end) if os.path.exists(end) else (
        snapshots[-1] if snapshots else None)
    return (snapshots[0] if snapshots else None), last


def dem_summary(output):
    """The `dem` section of the run's summary.json, or None where it has none."""
    try:
        with open(os.path.join(output, "summary.json")) as handle:
            return json.load(handle)["dem"]
    except (OSError, KeyError, TypeError, ValueError):
        return None


def bed_by_size(output, plots, first, last, dem):
    """The bed at the first snapshot and at the end (bed_snapshots), projected
    on the X-Z cross-section (seen from -y, the nearest particles in front),
    each particle a disc of its diameter coloured by its size class."""
    if first is None or last is None:
        return
    table = os.path.join(output, "sample_distribution.csv")
    if os.path.exists(table):
        diameters = np.atleast_1d(read_csv(table)["diameter_m"])
    else:  # a stored or imported run: the classes' largest diameters in the snapshot
        radius, size_class = first[1], first[2]
        diameters = np.array([2 * radius[size_class == k].max(initial=0)
                              for k in range(size_class.max() + 1)])
    colours = plt.cm.viridis(np.linspace(0, 1, len(diameters)))
    try:
        drum_radius = 0.5e3 * dem["drum"]["diameter_m"]
    except (KeyError, TypeError):
        drum_radius = None
    figure, axes = plt.subplots(1, 2, figsize=(11, 5.5), sharex=True, sharey=True)
    for axes_k, (position, radius, size_class, rotations), when in (
            (axes[0], first, "first snapshot"), (axes[1], last, "end")):
        position, radius = 1e3 * position, 1e3 * radius  # [mm]
        order = np.argsort(-position[:, 1])
        axes_k.add_collection(EllipseCollection(
            2 * radius[order], 2 * radius[order], 0, units="xy", offsets=position[order][:, [0, 2]],
            offset_transform=axes_k.transData, facecolors=colours[size_class[order]],
            edgecolors="k", linewidths=0.2))
        reach = np.max(np.abs(position[:, [0, 2]]) + radius[:, None])
        if drum_radius:
            axes_k.add_patch(Circle((0, 0), drum_radius, fill=False, color="0.4"))
            reach = max(reach, drum_radius)
        axes_k.set(xlim=(-1.05 * reach, 1.05 * reach), ylim=(-1.05 * reach, 1.05 * reach),
                   aspect="equal", xlabel="x [mm]", title=f"{when}, N_r = {rotations:.3g}")
    axes[0].set_ylabel("z [mm]")
    axes[1].legend(handles=[Patch(facecolor=colours[k], edgecolor="k",
                                  label=f"class {k}: d = {d * 1e6:.0f} um")
                            for k, d in enumerate(diameters)], fontsize=8, loc="upper right")
    figure.suptitle("The bed by size class, cross-section (X-Z) projection")
    save(figure, plots, "bed_by_size.png")


def zone_map(output, plots, last, dem):
    """The seed's Fig. 8 on the run's own drum and bed, at the end (the last
    of bed_snapshots): the axial zones C|B|A|B|C (five equal slabs of the
    length, seen from +x, Y-Z) and zone D (within its radius of the bed's
    centroid in X-Z), each particle a disc coloured by its zone."""
    try:
        length = 1e3 * dem["drum"]["length_m"]
        drum_radius = 0.5e3 * dem["drum"]["diameter_m"]
        zone_d_radius = 1e3 * dem["observables"]["zone_D_radius_m"]
    except (KeyError, TypeError):
        return
    if last is None or not zone_d_radius:
        return
    series = read_csv(os.path.join(output, "observables.csv"))
    centroid = 1e3 * np.array([np.atleast_1d(series["centroid x [m]"])[-1],
                               np.atleast_1d(series["centroid z [m]"])[-1]])
    position, radius, _, rotations = last
    position, radius = 1e3 * position, 1e3 * radius  # [mm]
    # Slab 0 to 4 from -L to +L: zones C, B, A, B, C.
    slab = np.clip(((position[:, 1] + 0.5 * length) / (length / 5)).astype(int), 0, 4)
    axial_zone = np.array([2, 1, 0, 1, 2])[slab]
    axial_colours = np.array(["tab:red", "tab:orange", "tab:blue"])
    in_d = np.hypot(position[:, 0] - centroid[0], position[:, 2] - centroid[1]) < zone_d_radius
    figure, axes = plt.subplots(1, 2, figsize=(12, 5.5),
                                gridspec_kw={"width_ratios": [max(length, 0.3), 2 * drum_radius]})
    # Y-Z, the nearest to the viewer (largest x) drawn last.
    order = np.argsort(position[:, 0])
    axes[0].add_collection(EllipseCollection(
        2 * radius[order], 2 * radius[order], 0, units="xy",
        offsets=position[order][:, [1, 2]], offset_transform=axes[0].transData,
        facecolors=axial_colours[axial_zone[order]], edgecolors="k", linewidths=0.2))
    for k in range(6):
        axes[0].axvline(-0.5 * length + k * length / 5, color="0.3", lw=0.8)
    for k, name in enumerate("CBABC"):
        axes[0].text(-0.5 * length + (k + 0.5) * length / 5, 1.02 * drum_radius, name,
                     ha="center", va="bottom")
    axes[0].set(xlim=(-0.55 * length, 0.55 * length), ylim=(-1.05 * drum_radius,
                                                             1.12 * drum_radius),
                aspect="equal", xlabel="y (axis) [mm]", ylabel="z [mm]",
                title="axial zones: five slabs C|B|A|B|C")
    axes[0].legend(handles=[Patch(facecolor=axial_colours[k], edgecolor="k", label=f"zone {name}")
                            for k, name in enumerate("ABC")], fontsize=8, loc="center")
    # X-Z, seen from -y (the nearest drawn last).
    order = np.argsort(-position[:, 1])
    axes[1].add_collection(EllipseCollection(
        2 * radius[order], 2 * radius[order], 0, units="xy",
        offsets=position[order][:, [0, 2]], offset_transform=axes[1].transData,
        facecolors=np.where(in_d[order], "tab:green", "0.8"), edgecolors="k", linewidths=0.2))
    axes[1].add_patch(Circle((0, 0), drum_radius, fill=False, color="0.4"))
    axes[1].add_patch(Circle(tuple(centroid), zone_d_radius, fill=False, color="tab:green",
                             lw=1.5))
    axes[1].plot(*centroid, "k+")
    axes[1].set(xlim=(-1.05 * drum_radius, 1.05 * drum_radius),
                ylim=(-1.05 * drum_radius, 1.05 * drum_radius), aspect="equal", xlabel="x [mm]",
                title=f"zone D: within {zone_d_radius:.3g} mm of the bed's centroid")
    axes[1].legend(handles=[Patch(facecolor="tab:green", edgecolor="k", label="zone D"),
                            Patch(facecolor="0.8", edgecolor="k", label="outside")],
                   fontsize=8, loc="upper right")
    figure.suptitle(f"The zones of the seed's Fig. 8 on this drum, N_r = {rotations:.3g}")
    save(figure, plots, "zone_map.png")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    output = sys.argv[1]
    plots = os.path.join(output, "plots")
    os.makedirs(plots, exist_ok=True)
    sample_distribution(output, plots)
    first, last = bed_snapshots(output)  # every snapshot read once
    dem = dem_summary(output)
    bed_by_size(output, plots, first, last, dem)
    if os.path.exists(os.path.join(output, "observables.csv")):
        time_series(output, plots)
        zone_map(output, plots, last, dem)
        trajectories(output, plots)
        velocity_fields(output, plots)
        forces(output, plots)
        stress_profiles(output, plots)


if __name__ == "__main__":
    main()
