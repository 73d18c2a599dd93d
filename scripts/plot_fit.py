#!/usr/bin/python3
"""Draws the data behind the kinematic fit of a run's output folder.

Usage: plot_fit.py OUTPUT_DIR

Reads OUTPUT_DIR/fit/segregation_velocity.csv and OUTPUT_DIR/fit/kinematic_fit.json
(docs/fit.md) and writes, atomically,
OUTPUT_DIR/plots/fit_segregation.png: each class's segregation velocity
w_k = (u_k - u) . e at the nodes of the flowing layer against the closure's
shear term x_k, the weighted means in bins of x_k, and the fitted line
w = S x with its 95 % interval; where the fit of A ran (fit/displacements.csv),
OUTPUT_DIR/plots/fit_diffusion.png: each bin's variance of the displacement
normal to the flow against the lag with the fitted lines, and the bins'
D against gammadot dbar^2 with the fitted D = A gammadot dbar^2.
Needs numpy and matplotlib (Debian: python3-matplotlib).
"""

import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_drum import plt, save  # noqa: E402


def main():
    output = sys.argv[1]
    plots = os.path.join(output, "plots")
    os.makedirs(plots, exist_ok=True)
    data = np.atleast_2d(np.genfromtxt(os.path.join(output, "fit", "segregation_velocity.csv"),
                                       delimiter=",", skip_header=1))
    with open(os.path.join(output, "fit", "kinematic_fit.json")) as handle:
        fit = json.load(handle)
    k, x, w, weight = data[:, 0].astype(int), data[:, 1], data[:, 2], data[:, 3]
    figure, axes = plt.subplots(figsize=(6, 4.5))
    colours = plt.cm.viridis(np.linspace(0, 1, k.max() + 1))
    for size_class in range(k.max() + 1):
        mine = k == size_class
        axes.scatter(x[mine], 1e3 * w[mine], s=4, alpha=0.3, color=colours[size_class],
                     label=f"class {size_class}")
    edges = np.quantile(x, np.linspace(0, 1, 13))
    centres, means = [], []
    for low, high in zip(edges[:-1], edges[1:]):
        inside = (x >= low) & (x <= high)
        if weight[inside].sum() > 0:
            centres.append(np.average(x[inside], weights=weight[inside]))
            means.append(np.average(w[inside], weights=weight[inside]))
    axes.plot(centres, 1e3 * np.array(means), "ko", label="binned mean")
    line = np.linspace(x.min(), x.max(), 2)
    s, (low, high) = fit["segregation_length_m"], fit["segregation_length_interval_m"]
    axes.plot(line, 1e3 * s * line, "r-",
              label=f"S = {1e6 * s:.3g} um ({1e6 * low:.3g} to {1e6 * high:.3g}), "
                    f"C = {fit['segregation_coefficient']:.3g}")
    axes.fill_between(line, 1e3 * low * line, 1e3 * high * line, color="r", alpha=0.2)
    axes.set_xlabel("shear term x_k [1/s]")
    axes.set_ylabel("segregation velocity w_k [mm/s]")
    axes.set_title(f"kinematic fit, {fit['points']} points, {fit['snapshots']} snapshots")
    axes.legend(fontsize=7)
    save(figure, plots, "fit_segregation.png")
    if fit.get("diffusion_records"):
        draw_diffusion(output, plots, fit)


def draw_diffusion(output, plots, fit):
    data = np.atleast_2d(np.genfromtxt(os.path.join(output, "fit", "displacements.csv"),
                                       delimiter=",", skip_header=1))
    bins = data[:, 0].astype(int)
    figure, (msd, slope) = plt.subplots(1, 2, figsize=(11, 4.5))
    colours = plt.cm.plasma(np.linspace(0, 0.9, bins.max() + 1))
    mixing, diffusion = [], []
    for b in range(bins.max() + 1):
        mine = data[bins == b]
        lag, variance, d = 1e3 * mine[:, 3], 1e12 * mine[:, 4], mine[0, 5]
        msd.plot(lag, variance, "o", color=colours[b],
                 label=f"gammadot dbar^2 = {1e9 * mine[0, 1]:.3g} um^2/ms")
        # The fitted line: slope 2 D through the bins' mean point.
        msd.plot(lag, variance.mean() + 2 * d * 1e9 * (lag - lag.mean()), "-", color=colours[b])
        mixing.append(mine[0, 1])
        diffusion.append(d)
    msd.set_xlabel("lag [ms]")
    msd.set_ylabel("<dz'^2> normal to the flow [um^2]")
    msd.legend(fontsize=6)
    a, (low, high) = fit["diffusion_coefficient"], fit["diffusion_coefficient_interval"]
    slope.plot(1e9 * np.array(mixing), 1e9 * np.array(diffusion), "ko", label="bins")
    line = np.linspace(0, max(mixing), 2)
    slope.plot(1e9 * line, 1e9 * a * line, "r-", label=f"A = {a:.3g} ({low:.3g} to {high:.3g})")
    slope.fill_between(1e9 * line, 1e9 * low * line, 1e9 * high * line, color="r", alpha=0.2)
    slope.set_xlabel("gammadot dbar^2 [um^2/ms]")
    slope.set_ylabel("D [um^2/ms]")
    exponent = fit.get("diffusion_variance_growth_exponent")
    growth = f"; <dz'^2> ~ t^{exponent:.2f}" if exponent is not None else ""
    slope.set_title(f"{fit['diffusion_displacements']} displacements, "
                    f"{fit['diffusion_records']} snapshots{growth}", fontsize=9)
    slope.legend(fontsize=8)
    save(figure, plots, "fit_diffusion.png")


if __name__ == "__main__":
    main()
