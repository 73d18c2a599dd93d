#!/usr/bin/python3
"""Stability maps: where the DEM's time integration and the continuum's
discretisation fail, each failure as the program itself reports it.

DEM (`run_case --mode dem`, DEM/Allow unstable time step = true): dt swept
in units of the normal-spring limit of the smallest pair, dt_pair =
2 sqrt(m*/k_n), for explicit and implicit dashpots, at the seed's stiffness
and at scaled ones (damping scaled with sqrt(k), so that every pair keeps its
damping ratio: every limit is then the same multiple of dt_pair). Each run
covers a fixed simulated time (the filled bed collapsing for --settle
seconds, then --rotations of the turning drum) and ends as run_case says:
bounded (exit 0) or a blow-up (exit 3, with dem.blow_up: non-finite state,
kinetic energy above its bound, particles lost, an overlap above
DEM/Maximum overlap). A bounded run's share of sliding contacts is recorded
too: beyond the tangential-spring limits the Coulomb cap turns the
instability into spurious sliding rather than a blow-up.

Continuum (`run_case --mode continuum`, the analytic flowing layer from a
uniform mixture): the cell Peclet number swept through A for plain
Galerkin, SUPG, and SUPG with discontinuity capturing, each run's
over- and undershoot (continuum.bounds) and largest cell Peclet number as it
reports them; the time step swept for Crank-Nicolson and BDF2, with zone D's
error against the smallest step and Newton failures (exit 3).
"""

import argparse
import json
import math
import pathlib
import sys

from speed_accuracy import run_once

DENSITY = 3500.0
D_MIN = 1e-5
SEED_K_N, SEED_K_T, SEED_GAMMA = 100.0, 80.0, 5e-5


def pair_limit(scale):
    """2 sqrt(m*/k_n) of the smallest pair at the seed's stiffness times scale."""
    mass = DENSITY * math.pi / 6 * D_MIN ** 3
    return 2 * math.sqrt(0.5 * mass / (SEED_K_N * scale))


def blow_up_kind(text):
    for key, kind in (("non-finite", "non-finite"), ("kinetic energy", "energy"),
                      ("left the drum", "lost particles"), ("overlap", "overlap")):
        if key in text:
            return kind
    return "other"


def dem_map(a):
    rows = []
    for scale in a.scales:
        for dashpots in ("explicit", "implicit"):
            for ratio in a.ratios:
                dt = ratio * pair_limit(scale)
                gamma = SEED_GAMMA * math.sqrt(scale)
                folder = a.workdir / "dem" / f"k{scale:g}_{dashpots}_dt{ratio:g}"
                line = [str(a.run_case), str(a.cases / "drum_alpha5"), "--mode", "dem", "--quiet",
                        "--threads", "1", "--output", str(folder)]
                for assignment in (f"Sample/Number of particles={a.particles}",
                                   # never settled by energy: a fixed collapse time
                                   "Drum/Settling energy fraction=1e-9",
                                   f"Drum/Maximum settling time={a.settle:g}",
                                   f"Drum/Rotations={a.rotations:g}",
                                   f"DEM/Normal stiffness={SEED_K_N * scale:.6g}",
                                   f"DEM/Tangential stiffness={SEED_K_T * scale:.6g}",
                                   f"DEM/Normal damping={gamma:.6g}",
                                   f"DEM/Tangential damping={gamma:.6g}",
                                   f"DEM/Time step={dt:.6g}",
                                   f"DEM/Dashpot integration={dashpots}",
                                   "DEM/Allow unstable time step=true",
                                   f"Output/Interval={a.settle / 20:g}",
                                   "Output/Displacement lags=0"):
                    line += ["--set", assignment]
                record = run_once(line, folder)
                row = {"stiffness_scale": scale, "dashpots": dashpots, "dt_over_pair_limit": ratio,
                       "time_step_s": dt, "exit_status": record["exit_status"],
                       "cpu_seconds": record["cpu_seconds"]}
                summary_file = folder / "summary.json"
                if summary_file.exists():
                    dem = json.loads(summary_file.read_text())["dem"]
                    row["outcome"] = (blow_up_kind(dem["blow_up"]) if "blow_up" in dem
                                      else "bounded")
                    row["blow_up"] = dem.get("blow_up", "")
                    row["largest_overlap_over_d_min"] = dem["largest_overlap_over_d_min"]
                    row["sliding_share"] = dem["contacts"]["sliding_share"]
                    row["lost_particles"] = dem["lost_particles"]
                    row["limits_over_pair_limit"] = {
                        name: limit["limit_seconds"] / pair_limit(scale)
                        for name, limit in dem["stability"].items()}
                else:
                    row["outcome"] = f"exit {record['exit_status']}"
                print(json.dumps({k: v for k, v in row.items() if k != "limits_over_pair_limit"}),
                      file=sys.stderr, flush=True)
                rows.append(row)
    return rows


def continuum_line(a, folder, assignments):
    line = [str(a.run_case), str(a.cases / "drum_alpha5"), "--mode", "continuum", "--preset",
            "ci", "--quiet", "--threads", "1", "--output", str(folder)]
    for assignment in ["Continuum/Kinematics=flowing layer", "Continuum/Initial mixture=uniform",
                       f"Continuum/Rotations={a.continuum_rotations:g}",
                       f"Continuum/Output interval={a.continuum_rotations / 16:g}"] + assignments:
        line += ["--set", assignment]
    return line


def continuum_row(folder, record, **keys):
    row = dict(keys, exit_status=record["exit_status"], cpu_seconds=record["cpu_seconds"])
    summary_file = folder / "summary.json"
    if summary_file.exists() and "continuum" in json.loads(summary_file.read_text()):
        c = json.loads(summary_file.read_text())["continuum"]
        row.update(undershoot=c["bounds"]["undershoot"], overshoot=c["bounds"]["overshoot"],
                   bounds_kept=c["bounds"]["kept"],
                   largest_cell_peclet_number=c["largest_cell_peclet_number"],
                   layer_peclet_number=c.get("largest_cell_peclet_number_in_the_layer"),
                   # A run that failed before its first output past the start has none.
                   zone_D_last=(c["last"] or c["first"])["zone_D_share"],
                   rotations=c["rotations"],
                   convergence_failure=c.get("convergence_failure", ""))
    print(json.dumps(row), file=sys.stderr, flush=True)
    return row


def peclet_map(a):
    rows = []
    schemes = (("galerkin", "galerkin", "false"), ("supg", "supg", "false"),
               ("supg + capturing", "supg", "true"))
    for name, stabilisation, capturing in schemes:
        for coefficient in a.diffusion_coefficients:
            folder = a.workdir / "peclet" / f"{stabilisation}_dc{capturing}_A{coefficient:g}"
            line = continuum_line(a, folder, [f"Continuum/Stabilisation={stabilisation}",
                                              f"Continuum/Discontinuity capturing={capturing}",
                                              f"Continuum/Diffusion coefficient={coefficient:g}",
                                              f"Continuum/Mesh refinements={a.refinements}"])
            rows.append(continuum_row(folder, run_once(line, folder), scheme=name,
                                      diffusion_coefficient=coefficient))
    return rows


def time_step_map(a):
    rows = []
    for scheme in ("crank-nicolson", "bdf2"):
        for dt in a.time_steps:
            folder = a.workdir / "time_step" / f"{scheme}_dt{dt:g}"
            line = continuum_line(a, folder, [f"Continuum/Time scheme={scheme}",
                                              f"Continuum/Time step={dt:g}",
                                              f"Continuum/Mesh refinements={a.refinements}"])
            rows.append(continuum_row(folder, run_once(line, folder), scheme=scheme,
                                      time_step_periods=dt))
        finished = [r for r in rows if r["scheme"] == scheme and "zone_D_last" in r
                    and not r["convergence_failure"]]
        finest = min(finished, key=lambda r: r["time_step_periods"])
        for r in finished:
            r["zone_D_error_pp"] = 100 * abs(r["zone_D_last"] - finest["zone_D_last"])
        # The observed order between successive steps (against the finest).
        ordered = sorted(finished, key=lambda r: r["time_step_periods"])
        for coarse, fine in zip(ordered[2:], ordered[1:]):
            if coarse["zone_D_error_pp"] > 0 and fine["zone_D_error_pp"] > 0:
                coarse["observed_order"] = (math.log(coarse["zone_D_error_pp"] /
                                                     fine["zone_D_error_pp"]) /
                                            math.log(coarse["time_step_periods"] /
                                                     fine["time_step_periods"]))
    return rows


OUTCOME_COLOURS = {"bounded": "#4daf4a", "non-finite": "#e41a1c", "energy": "#ff7f00",
                   "lost particles": "#984ea3", "overlap": "#a65628", "other": "#999999"}


def label_log_axes(axis, xlabel, ylabel, title):
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.set_title(title, fontsize=9)
    axis.legend(fontsize=7)


def draw(result, output):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    dem = result["dem"]
    # DEM: one row per (stiffness, dashpots), one cell per dt.
    labels = []
    for i, (scale, dashpots) in enumerate(dict.fromkeys((r["stiffness_scale"], r["dashpots"])
                                                        for r in dem)):
        labels.append(f"k = {scale:g} k_seed\n{dashpots} dashpots")
        for r in (r for r in dem if r["stiffness_scale"] == scale and r["dashpots"] == dashpots):
            colour = OUTCOME_COLOURS.get(r["outcome"], "#999999")
            axes[0].scatter(r["dt_over_pair_limit"], i, s=150, marker="s", color=colour,
                            edgecolor="k", linewidth=0.4)
            if r["outcome"] == "bounded":
                axes[0].annotate(f"{100 * r['sliding_share']:.0f}%",
                                 (r["dt_over_pair_limit"], i), fontsize=6, ha="center",
                                 xytext=(0, 9), textcoords="offset points")
    limits = next(r["limits_over_pair_limit"] for r in dem if "limits_over_pair_limit" in r)
    for name, value in limits.items():
        axes[0].axvline(value, color="0.6", lw=0.6, ls=":")
        axes[0].annotate(name.replace("_", " "), (value, len(labels) - 0.4), rotation=90,
                         fontsize=5, va="top", ha="right", color="0.4")
    axes[0].set_xscale("log")
    axes[0].set_yticks(range(len(labels)), labels, fontsize=7)
    axes[0].set_ylim(-0.6, len(labels) - 0.3)
    axes[0].set_xlabel("dt / (2 sqrt(m*/k_n)) of the smallest pair")
    axes[0].set_title("DEM: outcome (label: share of sliding contacts)", fontsize=9)
    for kind, colour in OUTCOME_COLOURS.items():
        axes[0].scatter([], [], marker="s", color=colour, label=kind)
    axes[0].legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=6)

    floor = 1e-6  # bounded runs (no over- or undershoot at all) drawn here
    for scheme in dict.fromkeys(r["scheme"] for r in result["peclet"]):
        rows = [r for r in result["peclet"] if r["scheme"] == scheme and "overshoot" in r]
        rows.sort(key=lambda r: r["layer_peclet_number"])
        finished = [r for r in rows if not r["convergence_failure"]]
        line, = axes[1].plot([r["layer_peclet_number"] for r in finished],
                             [max(r["overshoot"], r["undershoot"], floor) for r in finished],
                             "o-", label=scheme)
        failed = [r for r in rows if r["convergence_failure"]]
        axes[1].scatter([r["layer_peclet_number"] for r in failed], [1.0] * len(failed),
                        marker="x", color=line.get_color())
    axes[1].axhline(1e-3, color="k", lw=0.6, ls="--", label="tolerance 1e-3")
    axes[1].scatter([], [], marker="x", color="k", label="solver failed (exit 3), at 1")
    label_log_axes(axes[1], "largest cell Peclet number in the flowing layer",
                   "largest over- or undershoot of c_k", "continuum: Peclet sweep (through A)")

    for scheme in ("crank-nicolson", "bdf2"):
        rows = [r for r in result["time_step"] if r["scheme"] == scheme
                and r.get("zone_D_error_pp", 0) > 0]
        axes[2].plot([r["time_step_periods"] for r in rows],
                     [r["zone_D_error_pp"] for r in rows], "o-", label=scheme)
        unbounded = [r for r in rows if not r["bounds_kept"]]
        axes[2].scatter([r["time_step_periods"] for r in unbounded],
                        [r["zone_D_error_pp"] for r in unbounded], s=90, facecolor="none",
                        edgecolor="r")
        failed = [r for r in result["time_step"] if r["scheme"] == scheme
                  and (r["exit_status"] != 0 or r.get("convergence_failure"))]
        for r in failed:
            axes[2].axvline(r["time_step_periods"], color="r", lw=0.6)
    axes[2].scatter([], [], s=90, facecolor="none", edgecolor="r",
                    label="c_k left [0, 1] by more than 1e-3")
    label_log_axes(axes[2], "time step [drum periods]", "zone D share vs the smallest step [pp]",
                   "continuum: time-step sweep (red line: Newton failed)")
    figure.tight_layout()
    figure.savefig(output, dpi=130)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", type=pathlib.Path, default=pathlib.Path("cases"))
    parser.add_argument("--run-case", type=pathlib.Path,
                        default=pathlib.Path("build/apps/run_case"))
    parser.add_argument("--workdir", type=pathlib.Path, default=pathlib.Path("stability_map"))
    parser.add_argument("--scales", type=float, nargs="+", default=[1.0, 0.01],
                        help="contact stiffness over the seed's")
    parser.add_argument("--ratios", type=float, nargs="+",
                        default=[0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0])
    parser.add_argument("--particles", type=int, default=300)
    parser.add_argument("--settle", type=float, default=0.012, help="[s] of collapse")
    parser.add_argument("--rotations", type=float, default=0.1)
    parser.add_argument("--diffusion-coefficients", type=float, nargs="+",
                        default=[1.0, 0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3])
    parser.add_argument("--time-steps", type=float, nargs="+",
                        default=[0.0025, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5])
    parser.add_argument("--refinements", type=int, default=4)
    parser.add_argument("--continuum-rotations", type=float, default=2)
    parser.add_argument("--only", choices=["dem", "continuum"])
    parser.add_argument("--output", type=pathlib.Path,
                        default=pathlib.Path("stability_map/stability_map"))
    a = parser.parse_args()
    a.run_case = a.run_case.resolve()

    result_file = a.output.with_suffix(".json")
    result = json.loads(result_file.read_text()) if result_file.exists() else {}
    if a.only != "continuum":
        result["dem"] = dem_map(a)
    if a.only != "dem":
        result["peclet"] = peclet_map(a)
        result["time_step"] = time_step_map(a)
    a.output.parent.mkdir(parents=True, exist_ok=True)
    result_file.write_text(json.dumps(result, indent=1) + "\n")
    if all(k in result for k in ("dem", "peclet", "time_step")):
        draw(result, a.output.with_suffix(".png"))


if __name__ == "__main__":
    main()
