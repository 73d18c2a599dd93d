#!/usr/bin/env python3
"""Makes the stored reference of a case's ci preset, which the `case` tests compare with.

Usage: make_case_reference.py CASE_DIR [--seeds 5] [--run-case build/apps/run_case]
                              [--runs-dir DIR] [--jobs 2]

Runs the ci preset once per random seed (Sample/Random seed = 1..SEEDS), each
on one thread, JOBS at a time, and reads from each summary.json the window
averages of the observables the test checks. It then writes into
CASE_DIR/reference/:
  ci_observables.txt  the values of seed 1, the run the test repeats;
  ci_tolerances.txt   per value, 3 standard deviations over the seeds: a run
                      that differs by more is more than seed-to-seed noise.
A seed whose summary.json is already in RUNS_DIR is not run again.
"""

import argparse
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys

# (key in summary.json's dem.observables.average, column name)
OBSERVABLES = (
    ("beta_from_vertical_deg", "beta_from_vertical_deg"),
    ("active_share", "active_share"),
    ("zone_D_share", "zone_D_share"),
    ("radial_segregation_index", "radial_segregation_index"),
    ("lacey_index", "lacey_index"),
)
HEADER = "# " + " ".join(name for _, name in OBSERVABLES) + \
    " (ci preset, averages over the window of summary.json)"


def run_seed(run_case, case, runs_dir, seed):
    output = os.path.join(runs_dir, f"seed{seed}")
    summary = os.path.join(output, "summary.json")
    if not os.path.exists(summary):
        subprocess.run([run_case, case, "--mode", "dem", "--preset", "ci", "--quiet",
                        "--threads", "1", "--set", f"Sample/Random seed={seed}",
                        "--output", output, "--overwrite"], check=True)
    with open(summary) as handle:
        average = json.load(handle)["dem"]["observables"]["average"]
    return [average[key] for key, _ in OBSERVABLES]


def write_line(path, header, values):
    temporary = path + ".tmp"
    with open(temporary, "w") as handle:
        handle.write(header + "\n" + " ".join(f"{v:.10g}" for v in values) + "\n")
    os.replace(temporary, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--run-case", default="build/apps/run_case")
    parser.add_argument("--runs-dir", default="output/reference_runs")
    parser.add_argument("--jobs", type=int, default=2)
    arguments = parser.parse_args()
    if arguments.seeds < 5:
        sys.exit("make_case_reference: at least 5 seeds set a spread")

    with concurrent.futures.ThreadPoolExecutor(arguments.jobs) as pool:
        results = list(pool.map(
            lambda seed: run_seed(arguments.run_case, arguments.case, arguments.runs_dir, seed),
            range(1, arguments.seeds + 1)))
    tolerances = [3 * statistics.stdev(column) for column in zip(*results)]
    for seed, values in enumerate(results, start=1):
        print(f"seed {seed}: " + " ".join(f"{v:.4g}" for v in values))
    print("3 sigma: " + " ".join(f"{t:.4g}" for t in tolerances))

    folder = os.path.join(arguments.case, "reference")
    os.makedirs(folder, exist_ok=True)
    write_line(os.path.join(folder, "ci_observables.txt"), HEADER, results[0])
    write_line(os.path.join(folder, "ci_tolerances.txt"),
               f"# absolute tolerance per value: 3 standard deviations over {arguments.seeds} "
               "seeds (scripts/make_case_reference.py)", tolerances)


if __name__ == "__main__":
    main()
