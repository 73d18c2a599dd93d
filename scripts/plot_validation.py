#!/usr/bin/python3
"""Compares drum runs with the seed paper's numbers: figures and a Markdown table.

Usage: plot_validation.py OUTPUT_DIR [OUTPUT_DIR ...] --figures PREFIX

Reads each run's observables.csv and summary.json (run_case --mode dem) and
writes PREFIX_shares.png (n+ and n-, zones A, B, C and D against N_r, the
seed's values dashed) and PREFIX_slope.png (beta from the vertical against
N_r, the seed's 40.75 +- 1.75 degrees shaded); it prints a Markdown table of
the window averages beside the seed's, with the regime, the range of beta and
the period of its largest oscillation (a slumping bed's avalanches).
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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--figures", required=True, help="path prefix of the PNG files")
    arguments = parser.parse_args()

    shares, axes_shares = plt.subplots(1, 3, figsize=(15, 4.2))
    slope, axes_slope = plt.subplots(figsize=(7, 4))
    print("| run | N_p | rotations | regime | beta from vertical [deg] (range; period) | n+ | n- "
          "| zone A | zone B | zone C | zone D (start -> average) | radial segregation index "
          "| Lacey |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for run in arguments.runs:
        with open(os.path.join(run, "summary.json")) as handle:
            summary = json.load(handle)
        dem = summary["dem"]
        observables = dem["observables"]
        alpha = summary["parameters"]["Sample"]["Size ratio"]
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

    axes_slope.axhspan(40.75 - 1.75, 40.75 + 1.75, color="0.85", label="seed")
    axes_slope.set(xlabel="N_r", ylabel="beta from the vertical [deg]",
                   title="Dynamic slope angle")
    axes_slope.legend(fontsize=8)
    save(slope, *os.path.split(arguments.figures + "_slope.png"))


if __name__ == "__main__":
    main()
