#!/usr/bin/python3
"""Which softened contact law gives the seed's drum the seed's answer: runs of
the seed's law at its own stiffness (the reference, every contact resolved)
and softened copies of it, several random seeds each, and the table of the
measures the seed reports, each law's seed mean against the reference's,
judged by the spread between the reference's seeds.

A softened law scales both stiffnesses by s and both dampings by sqrt(s):
every pair keeps its damping ratio, so its restitution, and the time step
grows as 1/sqrt(s), which keeps every stability limit at the same fraction
(docs/speed_accuracy.md, "A law the scene needs"). What softening can change
is the overlap: the rigidity criterion (the seed's) is that the static overlap
at the bottom of the settled bed stays below 1 % of d_min, measured here as the
largest overlap of the bed when it counts as settled.

Every run is `run_case CASE --mode dem` with --set lines (four particle
snapshots per rotation, with their lagged ones, so that the fit stage can
read them later: `run_case CASE --mode fit --from FOLDER`), in
WORKDIR/alpha<a>/scale_<s>/seed_<n>/, with a run.json (command, exit status,
CPU and wall seconds summed over its invocations). The runs are long (the
reference at 10,000 particles takes hours): each invocation gives every run
what is left of --max-wall-time, a run that stops there (exit status 4) goes
on with --resume at the next invocation, and a finished run is not run again.
--analyse-only writes the tables from what has finished.
"""

import argparse
import json
import math
import os
import pathlib
import re
import statistics
import subprocess
import sys
import time

SEED_STIFFNESS = (100.0, 80.0)  # N/m, normal and tangential
SEED_DAMPING = 5e-5  # N s/m, both
# 7.5 steps per contact of the smallest pair at the seed's stiffness (case.prm).
REFERENCE_TIME_STEP = 4e-8
EXIT_WALL_TIME = 4  # run_case: checkpoint written, go on with --resume

# The measures of the seed (summary.json, dem.observables.average) and how
# they are printed: key, column title, factor.
MEASURES = (("beta_from_vertical_deg", "beta [deg]", 1.0),
            ("active_share", "n+ [%]", 100.0),
            ("passive_share", "n- [%]", 100.0),
            ("zone_A_share", "zone A [%]", 100.0),
            ("zone_B_share", "zone B [%]", 100.0),
            ("zone_C_share", "zone C [%]", 100.0),
            ("zone_D_share", "zone D [%]", 100.0),
            ("radial_segregation_index", "radial index", 1.0))


def contact_law(scale):
    """--set lines of the seed's law with its stiffness scaled by @p scale.
    A softened law overlaps more where the bed first falls into place (a
    50 um sphere landing on the wall at 0.04 m/s: 19 % of d_min at 1/1,000
    of the seed's stiffness), so its blow-up guard, DEM/Maximum overlap, is
    d_min itself; the overlaps it reaches are in the table."""
    k_n, k_t = SEED_STIFFNESS
    gamma = SEED_DAMPING * math.sqrt(scale)
    law = [f"DEM/Normal stiffness={k_n * scale:.6g}",
           f"DEM/Tangential stiffness={k_t * scale:.6g}",
           f"DEM/Normal damping={gamma:.6g}", f"DEM/Tangential damping={gamma:.6g}",
           f"DEM/Time step={REFERENCE_TIME_STEP / math.sqrt(scale):.6g}"]
    return law + (["DEM/Maximum overlap=1"] if scale < 1 else [])


def run_folder(arguments, alpha, scale, seed):
    return arguments.workdir / f"alpha{alpha}" / f"scale_{scale:g}" / f"seed_{seed}"


def command(arguments, alpha, scale, seed):
    folder = run_folder(arguments, alpha, scale, seed)
    line = [str(arguments.run_case), str(arguments.cases / f"drum_alpha{alpha}"),
            "--mode", "dem", "--quiet", "--threads", str(arguments.threads),
            "--output", str(folder)]
    sets = [f"Sample/Number of particles={arguments.particles}",
            f"Sample/Random seed={seed}", f"Drum/Rotations={arguments.rotations:g}",
            f"Output/Interval={arguments.interval:g}",
            "Output/Snapshots per rotation=4"] + contact_law(scale)
    for assignment in sets:
        line += ["--set", assignment]
    return line


def read_record(folder):
    path = folder / "run.json"
    return json.loads(path.read_text()) if path.exists() else None


def write_record(folder, record):
    temporary = folder / "run.json.tmp"
    temporary.write_text(json.dumps(record, indent=1) + "\n")
    temporary.replace(folder / "run.json")


def finished(folder, line):
    record = read_record(folder)
    return (record is not None and record["command"][1:] == line[1:] and
            record["exit_status"] == 0 and (folder / "summary.json").exists())


def cpu_seconds_of(pid):
    """User and system CPU seconds of the running process @p pid (0 if gone)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def run(line, folder, seconds):
    """Runs @p line for at most @p seconds of wall time: a fresh run, or the
    resumption of the same command's checkpoint; returns its record."""
    record = read_record(folder)
    resumable = (record is not None and record["command"][1:] == line[1:] and
                 record["exit_status"] == EXIT_WALL_TIME and
                 (folder / "checkpoint.h5").exists())
    if not resumable:
        record = {"command": line, "cpu_seconds": 0.0, "wall_seconds": 0.0, "invocations": 0}
    folder.mkdir(parents=True, exist_ok=True)
    full = line + (["--resume"] if resumable else ["--overwrite"])
    full += ["--max-wall-time", f"{max(1, int(seconds))}"]
    with open(folder / "run.log", "a" if resumable else "w") as log:
        log.write(" ".join(full) + "\n")
        log.flush()
        started = time.monotonic()
        process = subprocess.Popen(full, stdout=log, stderr=subprocess.STDOUT)
        # The record is kept current while the run goes on, so that a
        # wrapper killed with the session loses at most half a minute of the
        # count, and the run stays resumable from its checkpoint.
        cpu_before, wall_before = record["cpu_seconds"], record["wall_seconds"]
        record["invocations"] += 1
        while True:
            pid, wait_status, usage = os.wait4(process.pid, os.WNOHANG)
            if pid != 0:
                break
            record.update(exit_status=EXIT_WALL_TIME, running=True,
                          cpu_seconds=cpu_before + cpu_seconds_of(process.pid),
                          wall_seconds=wall_before + time.monotonic() - started,
                          updated_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
            write_record(folder, record)
            time.sleep(30)
    record.pop("running", None)
    record["exit_status"] = os.waitstatus_to_exitcode(wait_status)
    record["wall_seconds"] = wall_before + time.monotonic() - started
    record["cpu_seconds"] = cpu_before + usage.ru_utime + usage.ru_stime
    record["threads"] = int(line[line.index("--threads") + 1])
    record["machine"] = os.uname().nodename
    record["updated_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    write_record(folder, record)
    return record


def run_all(arguments):
    """The runs in order: per seed, the cheap softened laws first, so that an
    invocation that ends early has finished whole rows."""
    deadline = time.monotonic() + arguments.max_wall_time
    for alpha in arguments.alpha:
        for seed in arguments.seeds:
            for scale in sorted(arguments.run_only or arguments.scales):
                folder = run_folder(arguments, alpha, scale, seed)
                line = command(arguments, alpha, scale, seed)
                if finished(folder, line):
                    continue
                left = deadline - time.monotonic()
                if left < 60:
                    print("law_validation: wall time used up; go on with the same command",
                          file=sys.stderr)
                    return False
                record = run(line, folder, left)
                print(f"alpha {alpha} scale {scale:g} seed {seed}: exit "
                      f"{record['exit_status']}, {record['cpu_seconds']:.0f} s of CPU so far",
                      file=sys.stderr, flush=True)
                if record["exit_status"] not in (0, EXIT_WALL_TIME):
                    print(f"law_validation: {folder}/run.log says why", file=sys.stderr)
    return True


# --- analysis -------------------------------------------------------------

def settled_overlap(folder):
    """Largest overlap / d_min of the bed at the last output before the drum
    turns (dem_statistics.csv, phase 0), and the largest while turning."""
    with open(folder / "dem_statistics.csv") as table:
        # Names are separated by ", " outside parentheses ("phase (0 settling, 1 turning)").
        header = re.split(r",\s*(?![^()]*\))", table.readline().lstrip("# ").strip())
        rows = [list(map(float, line.split(","))) for line in table if line.strip()]
    column = {name.split(" [")[0]: i for i, name in enumerate(header)}
    phase, overlap = column["phase (0 settling, 1 turning)"], column["largest overlap / d_min"]
    settling = [r[overlap] for r in rows if r[phase] == 0]
    turning = [r[overlap] for r in rows if r[phase] == 1]
    return (settling[-1] if settling else math.nan), (max(turning) if turning else math.nan)


def measures_of(folder):
    summary = json.loads((folder / "summary.json").read_text())
    average = summary["dem"]["observables"]["average"]
    values = {key: average[key] * factor for key, _, factor in MEASURES}
    values["settled_overlap"], values["turning_overlap"] = settled_overlap(folder)
    record = read_record(folder)
    values["cpu_seconds"] = record["cpu_seconds"]
    return values


def analyse(arguments):
    """The table per alpha: each law's seed mean and standard deviation, its
    difference from the reference's mean, and whether that is within the
    reference's seed range (largest minus smallest of its seeds)."""
    rows, data = [], {}
    for alpha in arguments.alpha:
        for scale in sorted(arguments.scales, reverse=True):
            per_seed = []
            for seed in arguments.seeds:
                folder = run_folder(arguments, alpha, scale, seed)
                if finished(folder, command(arguments, alpha, scale, seed)):
                    per_seed.append(measures_of(folder))
            data[(alpha, scale)] = per_seed
    keys = [key for key, _, _ in MEASURES]
    lines = [f"| alpha | stiffness / seed's | seeds | CPU per run [s] | settled overlap / d_min | "
             "largest overlap turning / d_min | "
             + " | ".join(title for _, title, _ in MEASURES) + " |",
             "| --- " * (6 + len(MEASURES)) + "|"]
    for alpha in arguments.alpha:
        reference = data.get((alpha, 1.0), [])
        for scale in sorted(arguments.scales, reverse=True):
            per_seed = data[(alpha, scale)]
            if not per_seed:
                continue
            cells = []
            entry = {"alpha": alpha, "scale": scale, "seeds": len(per_seed),
                     "cpu_seconds": statistics.mean(r["cpu_seconds"] for r in per_seed),
                     "settled_overlap_max": max(r["settled_overlap"] for r in per_seed),
                     "turning_overlap_max": max(r["turning_overlap"] for r in per_seed),
                     "measures": {}}
            for key in keys:
                values = [r[key] for r in per_seed]
                mean = statistics.mean(values)
                deviation = statistics.stdev(values) if len(values) > 1 else math.nan
                measure = {"per_seed": values, "mean": mean, "standard_deviation": deviation}
                cell = f"{mean:.3g} +- {deviation:.2g}"
                if reference and scale != 1.0:
                    reference_values = [r[key] for r in reference]
                    reference_range = max(reference_values) - min(reference_values)
                    difference = mean - statistics.mean(reference_values)
                    measure["difference"] = difference
                    measure["reference_seed_range"] = reference_range
                    measure["within_spread"] = abs(difference) <= reference_range
                    cell += f" ({difference:+.2g}{'' if measure['within_spread'] else ' !'})"
                entry["measures"][key] = measure
                cells.append(cell)
            rows.append(entry)
            lines.append(f"| {alpha} | {scale:g} | {len(per_seed)} | {entry['cpu_seconds']:.0f} | "
                         f"{entry['settled_overlap_max']:.2g} | {entry['turning_overlap_max']:.2g} | "
                         + " | ".join(cells) + " |")
    table = "\n".join(lines) + "\n"
    arguments.output.parent.mkdir(parents=True, exist_ok=True)
    arguments.output.with_suffix(".md").write_text(table)
    arguments.output.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    print(table)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    root = pathlib.Path(__file__).resolve().parent.parent
    parser.add_argument("--run-case", type=pathlib.Path, default=root / "build/apps/run_case")
    parser.add_argument("--cases", type=pathlib.Path, default=root / "cases")
    parser.add_argument("--workdir", type=pathlib.Path, required=True,
                        help="folder of the runs (outside the work tree: they are large)")
    parser.add_argument("--output", type=pathlib.Path, default=None,
                        help="prefix of the table (.md) and its data (.json); "
                        "default WORKDIR/law_validation")
    parser.add_argument("--alpha", type=int, nargs="+", default=[5])
    parser.add_argument("--particles", type=int, default=10000)
    parser.add_argument("--rotations", type=float, default=5)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--scales", type=float, nargs="+", default=[1.0, 0.01, 0.004, 0.001, 0.0001],
                        help="stiffness over the seed's; 1 is the reference, 0.004 the softest whose "
                        "largest static overlap at 50,000 particles stays below 1 %% of d_min at "
                        "alpha = 5 (docs/speed_accuracy.md)")
    parser.add_argument("--interval", type=float, default=0.005,
                        help="simulated seconds between two outputs of the observables")
    parser.add_argument("--run-only", type=float, nargs="+", default=None,
                        help="run only these of --scales (two invocations side by side can "
                        "share the laws); the table still covers them all")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--max-wall-time", type=float, default=3600,
                        help="seconds for this invocation; unfinished runs go on at the next")
    parser.add_argument("--analyse-only", action="store_true")
    arguments = parser.parse_args()
    if arguments.output is None:
        arguments.output = arguments.workdir / "law_validation"
    if 1.0 not in arguments.scales:
        parser.error("--scales must hold 1, the reference")
    if not arguments.analyse_only:
        run_all(arguments)
    analyse(arguments)


if __name__ == "__main__":
    main()
