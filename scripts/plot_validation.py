#!/usr/bin/python3
"""Compares drum runs with the seed paper's numbers: figures and a Markdown table.

Usage: plot_validation.py OUTPUT_DIR [OUTPUT_DIR ...] --figures PREFIX

Reads each run's observables.csv and summary.json (run_case --mode dem) and
writes PREFIX_shares.png (n+ and n-, zones A, B, C and D against N_r, the
seed's values dashed), PREFIX_slope.png (beta from the vertical against
N_r, the seed's 40.75 +- 1.75 degrees shaded), PREFIX_shares_by_alpha.png (the
seed's Fig. 7b: the window averages of n+ and n- against alpha, with fitted
lines where the runs span two size ratios) and PREFIX_zones_by_size.png
(from the snapshots of each rotation: the share of the small and of the large
particles in zones A and D); it prints Markdown tables of the window averages
beside the seed's, with the regime, the range of beta and the period of its
largest oscillation (a slumping bed's avalanches), and of the zones by size.
"""

import argparse
import json
import os

import numpy as np

from plot_drum import plt, read_csv, save


def dominant_period(n_r, values):
    """The period [rotations] of the largest Fourier component of a series
    sampled evenly in N_r, its mean removed; None if it has no finite span."""
    finite = np.isfinite(values)
    if finite.sum() < 8:
        return None
    n_r, values = n_r[finite], values[finite]
    spectrum = np.abs(np.fft.rfft(values - values.mean()))
    frequencies = np.fft.rfftfreq(len(values), d=np.mean(np.diff(n_r)))
    k = 1 + np.argmax(spectrum[1:])
    return 1 / frequencies[k]


def zones_by_size(run, summary):
    """Per whole rotation (snapshots/rotation_N.h5, and particles.h5 at the
    end): the share of the small
    and of the large particles (classes below and above the middle one, as
    the observables split them) in zone A (the middle fifth of the length) and
    in zone D (zone D's radius about the bed's centroid in X-Z)."""
    import glob

    import h5py

    length = summary["dem"]["drum"]["length_m"]
    radius_d = summary["dem"]["observables"]["zone_D_radius_m"]
    n_classes = len(summary["dem"]["size_classes"]["diameter_m"])
    rows = []
    paths = glob.glob(os.path.join(run, "snapshots", "rotation_*.h5"))
    paths += glob.glob(os.path.join(run, "particles.h5"))  # the end of the rotation
    for path in paths:
        with h5py.File(path, "r") as snapshot:
            x = snapshot["particles/position"][()]
            k = snapshot["particles/size_class"][()]
            rotations = snapshot.attrs["rotations"]
        in_a = np.abs(x[:, 1]) < 0.1 * length
        centroid = x[:, [0, 2]].mean(axis=0)
        in_d = np.hypot(x[:, 0] - centroid[0], x[:, 2] - centroid[1]) < radius_d
        small, large = 2 * k + 1 < n_classes, 2 * k + 1 > n_classes
        rows.append((rotations, in_a[small].mean(), in_a[large].mean(), in_d[small].mean(),
                     in_d[large].mean()))
    return np.array(sorted(rows))


def shares_by_alpha(points, path):
    """The seed's Fig. 7b: the window averages of n+ and n- against alpha,
    one point per run, each with its least-squares line where the runs span
    two size ratios or more; the seed's 37.5 % and 62.5 % dotted."""
    figure, axes = plt.subplots(figsize=(6, 4))
    for column, name, marker in ((1, "active n+", "o"), (2, "passive n-", "s")):
        dots = axes.plot(points[:, 0], points[:, column], marker, label=name)[0]
        if len(np.unique(points[:, 0])) >= 2:
            slope, intercept = np.polyfit(points[:, 0], points[:, column], 1)
            print(f"| {name} against alpha | {intercept:.3f} % | {slope:+.3f} % per unit alpha |")
            alphas = np.linspace(points[:, 0].min(), points[:, 0].max(), 2)
            axes.plot(alphas, slope * alphas + intercept, color=dots.get_color(),
                      label=f"{name}: {intercept:.1f} % {slope:+.2f} % per unit alpha")
    for seed in (37.5, 62.5):
        axes.axhline(seed, color="k", ls=":", lw=0.8)
    axes.set(xlabel="size ratio alpha", ylabel="n [%] (window average)",
             title="Active and passive shares against alpha (seed Fig. 7b; seed dotted)")
    axes.legend(fontsize=7)
    save(figure, *os.path.split(path))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--figures", required=True, help="path prefix of the PNG files")
    arguments = parser.parse_args()

    shares, axes_shares = plt.subplots(1, 3, figsize=(15, 4.2))
    by_size, axes_size = plt.subplots(1, 2, figsize=(10, 4))
    size_rows = []
    slope, axes_slope = plt.subplots(figsize=(7, 4))
    print("| run | N_p | rotations | regime | beta from vertical [deg] (range; period) | n+ | n- "
          "| zone A | zone B | zone C | zone D (start -> average) | radial segregation index "
          "| Lacey |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    by_alpha = []  # (alpha, n+, n-) of each run's window average
    for run in arguments.runs:
        with open(os.path.join(run, "summary.json")) as handle:
            summary = json.load(handle)
        dem = summary["dem"]
        observables = dem["observables"]
        alpha = summary["parameters"]["Sample"]["Size ratio"]
        by_alpha.append((alpha, 100 * observables["average"]["active_share"],
                         100 * observables["average"]["passive_share"]))
        label = f"alpha = {alpha:g}, N_p = {dem['particles']}"
        series = read_csv(os.path.join(run, "observables.csv"))
        n_r = series["rotations [1]"]

        line, = axes_shares[0].plot(n_r, 100 * series["active share n+ [1]"], label=label)
        axes_shares[0].plot(n_r, 100 * series["passive share n- [1]"], color=line.get_color(),
                            ls="-.")
        for k, zone in enumerate("ABC"):
            axes_shares[1].plot(n_r, 100 * series[f"zone {zone} [1]"], color=line.get_color(),
                                ls=("-", "--", ":")[k], label=f"{label}, {zone}")
        axes_shares[2].plot(n_r, 100 * series["zone D [1]"], color=line.get_color(), label=label)
        axes_slope.plot(n_r, series["beta from vertical [deg]"], color=line.get_color(),
                        label=label)

        zones = zones_by_size(run, summary)
        if len(zones):
            for axes, (small, large), zone in ((axes_size[0], (1, 2), "A"),
                                               (axes_size[1], (3, 4), "D")):
                axes.plot(zones[:, 0], 100 * zones[:, small], "o-", color=line.get_color(),
                          label=f"{label}, small")
                axes.plot(zones[:, 0], 100 * zones[:, large], "s--", color=line.get_color(),
                          label=f"{label}, large")
                axes.set(xlabel="N_r", ylabel=f"share of the kind in zone {zone} [%]",
                         title=f"Zone {zone} by size")
            size_rows.append((label, zones[0], zones[-1]))

        window = n_r >= observables["averaging_from_rotations"]
        beta = series["beta from vertical [deg]"]
        period = dominant_period(n_r[window], beta[window])
        average = observables["average"]
        spread = observables["beta_from_vertical_spread_deg"]
        d_start = series["zone D [1]"][0]
        period_text = f"{period:.2f} rot" if period else "-"
        print(f"| {label} | {dem['particles']} | {dem['rotations']:.1f} "
              f"(average from {observables['averaging_from_rotations']:g}) "
              f"| {observables['regime']} "
              f"| {average['beta_from_vertical_deg']:.1f} ({spread['min']:.0f}-{spread['max']:.0f};"
              f" {period_text}) "
              f"| {100 * average['active_share']:.1f} % | {100 * average['passive_share']:.1f} % "
              f"| {100 * average['zone_A_share']:.1f} % | {100 * average['zone_B_share']:.1f} % "
              f"| {100 * average['zone_C_share']:.1f} % "
              f"| {100 * d_start:.1f} -> {100 * average['zone_D_share']:.1f} % "
              f"| {average['radial_segregation_index']:.3f} | {average['lacey_index']:.3f} |")
    print("| seed (alpha 2-5, N_p = 50,000) | 50,000 | 20 | rolling | 40.75 +- 1.75 | 37.5 % "
          "| 62.5 % | ~20 % rising | ~20 % rising | ~20 % falling | 52 % rising | - | - |")

    print()
    print("| run | from N_r -> to N_r | small in zone A | large in zone A | small in zone D "
          "| large in zone D |")
    print("| --- | --- | --- | --- | --- | --- |")
    for label, first, last in size_rows:
        print(f"| {label} | {first[0]:.2f} -> {last[0]:.2f} | "
              + " | ".join(f"{100 * first[c]:.1f} -> {100 * last[c]:.1f} %" for c in (1, 2, 3, 4))
              + " |")
    for axes in axes_size:
        axes.legend(fontsize=7)
    save(by_size, *os.path.split(arguments.figures + "_zones_by_size.png"))

    for seed in (37.5, 62.5):
        axes_shares[0].axhline(seed, color="k", ls=":", lw=0.8)
    axes_shares[0].set(xlabel="N_r", ylabel="n [%]",
                       title="Active (solid) and passive (dash-dot); seed dotted")
    axes_shares[1].axhline(20, color="k", ls=":", lw=0.8)
    axes_shares[1].set(xlabel="N_r", ylabel="n^a [%]", title="Zones A (solid), B, C (dotted)")
    axes_shares[2].axhline(52, color="k", ls=":", lw=0.8)
    axes_shares[2].set(xlabel="N_r", ylabel="n^r [%]", title="Zone D; seed's start dotted")
    for axes in axes_shares:
        axes.legend(fontsize=7)
    save(shares, *os.path.split(arguments.figures + "_shares.png"))

    print()
    print("| fitted line | n at alpha = 0 | slope |")
    print("| --- | --- | --- |")
    shares_by_alpha(np.array(by_alpha, dtype=float), arguments.figures + "_shares_by_alpha.png")

    axes_slope.axhspan(40.75 - 1.75, 40.75 + 1.75, color="0.85", label="seed")
    axes_slope.set(xlabel="N_r", ylabel="beta from the vertical [deg]",
                   title="Dynamic slope angle")
    axes_slope.legend(fontsize=8)
    save(slope, *os.path.split(arguments.figures + "_slope.png"))


if __name__ == "__main__":
    main()
