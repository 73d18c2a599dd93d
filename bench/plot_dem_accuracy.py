#!/usr/bin/env python3
"""Plot bench/dem_accuracy's output: restitution error against steps per
contact, and energy drift over time.  usage: plot_dem_accuracy.py DIR PNG"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def rows(path):
    with open(path) as f:
        return [line.strip().split(", ") for line in f if not line.startswith("#")]


directory, png = sys.argv[1], sys.argv[2]
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
restitution = rows(f"{directory}/restitution.csv")
for dashpot, marker in (("explicit", "o"), ("implicit", "s")):
    for zeta, colour in (("0.234", "tab:blue"), ("2.6", "tab:red")):
        data = [r for r in restitution if r[0] == dashpot and r[1] == zeta]
        steps = [float(r[2]) for r in data]
        error = [max(float(r[6]), 1e-6) for r in data]
        left.loglog(steps, error, marker=marker, color=colour,
                    linestyle="-" if dashpot == "implicit" else "--",
                    label=f"{dashpot}, zeta = {zeta} (e = {float(data[0][3]):.3f})")
left.axhline(0.01, color="grey", linewidth=0.8)
left.text(3.2, 0.011, "1 %", color="grey")
left.set_xlabel("steps per contact time t_c = pi sqrt(m*/k_n)")
left.set_ylabel("largest relative error of the restitution")
left.set_title("Head-on collision against the clipped spring-dashpot")
left.legend(fontsize=8)

energy = rows(f"{directory}/energy.csv")
for steps in sorted({r[0] for r in energy}, key=float):
    data = [r for r in energy if r[0] == steps]
    right.semilogy([float(r[2]) * 1e3 for r in data], [max(abs(float(r[3])), 1e-12) for r in data],
                   label=f"{float(steps):.0f} steps per contact")
right.axhline(1e-4, color="grey", linewidth=0.8)
right.set_xlabel("time [ms]")
right.set_ylabel("|E(t) / E(0) - 1|")
right.set_title("27 spheres, no damping, no friction")
right.legend(fontsize=8)
fig.tight_layout()
fig.savefig(png, dpi=120)
