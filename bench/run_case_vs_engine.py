#!/usr/bin/env python3
"""run_case's DEM stage against the bare engine (dem_drum_scene) on one bed.

Both turn the same start state (a LAMMPS data file, or a bed that
dem_drum_scene settles first) in the same drum (the benchmark scene's STL,
bench/dem_vs_liggghts.py's scene numbers), with the same law, time step and
dashpot integration, alternately (engine, run_case, engine, ...) at each
thread count; the table gives the median particle-steps per second of each
and their ratio. run_case runs as a user runs it (`--mode dem`, from
`Sample/Start state`), with its outputs: the observables, statistics and
snapshots of every output interval (--outputs of them in the run, so that
their cost is counted at the rate a short run pays it) and its checkpoints.

usage: bench/run_case_vs_engine.py --n 10000 --alpha 5 --start bench/data/flowing_alpha5_n10k.data
           [--kn 100 --kt 80 --gamma 5e-6 --dt 2e-8 --dashpot implicit]
           [--threads-list 1,2 --repeats 3 --steps 3000 --outputs 2]
           [--build-dir build --workdir DIR --output result.json]
       --start settle: dem_drum_scene settles the bed first (--settle-stiffness-scale,
       --settle-max-steps as in dem_vs_liggghts.py).
Not a test: timings drift between hours; compare ratios from one invocation.
Exit status: 0 done, 2 bad input, 1 a run failed.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPOSITORY = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import dem_vs_liggghts as benchmark  # noqa: E402  (the scene, number for number)


def refuse(message):
    print(f"run_case_vs_engine: {message}", file=sys.stderr)
    sys.exit(2)


def parse_arguments():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=10000)
    parser.add_argument("--alpha", type=float, default=5.0)
    parser.add_argument("--classes", type=int, default=5)
    parser.add_argument("--kn", type=float, default=100.0)
    parser.add_argument("--kt", type=float, default=80.0)
    parser.add_argument("--gamma", type=float, default=5e-6)
    parser.add_argument("--dt", type=float, default=2e-8)
    parser.add_argument("--dashpot", choices=["explicit", "implicit"], default="implicit")
    parser.add_argument("--start", required=True, help="a LAMMPS data file, or 'settle'")
    parser.add_argument("--settle-stiffness-scale", type=float)
    parser.add_argument("--settle-max-steps", type=int)
    parser.add_argument("--threads-list", default="1,2")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--steps", type=int, default=3000, help="timed steps of each run")
    parser.add_argument("--spin-steps", type=int, default=200,
                        help="the engine's untimed steps before them")
    parser.add_argument("--outputs", type=int, default=2,
                        help="run_case's output intervals in its run")
    parser.add_argument("--build-dir", default=os.path.join(REPOSITORY, "build"))
    parser.add_argument("--workdir", required=True)
    parser.add_argument("--output", help="result JSON (default WORKDIR/result.json)")
    args = parser.parse_args()
    args.threads = [int(t) for t in args.threads_list.split(",") if t]
    if not args.threads or min(args.threads) < 1 or args.repeats < 1 or args.steps < 1:
        refuse("--threads-list, --repeats and --steps take positive integers")
    if args.outputs < 1:
        refuse("--outputs takes a positive integer")
    args.workdir = os.path.abspath(args.workdir)
    args.output = os.path.abspath(args.output or os.path.join(args.workdir, "result.json"))
    build = os.path.abspath(args.build_dir)
    args.engine = os.path.join(build, "bench", "dem_drum_scene")
    args.run_case = os.path.join(build, "apps", "run_case")
    for binary in (args.engine, args.run_case):
        if not os.access(binary, os.X_OK):
            refuse(f"{binary} is missing: build it first (cmake --build {args.build_dir})")
    if args.start != "settle" and not os.path.isfile(args.start):
        refuse(f"--start {args.start}: no such file (a LAMMPS data file, or 'settle')")
    return args


def run(command, directory, log):
    with open(os.path.join(directory, log), "w") as out:
        status = subprocess.call(command, cwd=directory, stdout=out, stderr=subprocess.STDOUT)
    if status != 0:
        print(f"run_case_vs_engine: {' '.join(command)} failed ({status}); see "
              f"{os.path.join(directory, log)}", file=sys.stderr)
        sys.exit(1)


def write_scene(args):
    scene_directory = os.path.join(args.workdir, "scene")
    os.makedirs(scene_directory, exist_ok=True)
    saved = sys.argv
    sys.argv = ["dem_vs_liggghts.py", "--n", str(args.n), "--alpha", str(args.alpha),
                "--classes", str(args.classes), "--kn", str(args.kn), "--kt", str(args.kt),
                "--gamma", str(args.gamma), "--dt", str(args.dt)]
    scene = benchmark.write_scene(scene_directory, benchmark.parse_arguments())
    sys.argv = saved
    start = os.path.join(scene_directory, "start.data")
    if args.start == "settle":
        if not os.path.isfile(start):
            command = [args.engine, "settle", "--scene", "scene.json", "--output", "start.data",
                       "--threads", str(max(args.threads))]
            if args.settle_max_steps:
                command += ["--max-steps", str(args.settle_max_steps)]
            if args.settle_stiffness_scale:
                command += ["--stiffness-scale", str(args.settle_stiffness_scale)]
            run(command, scene_directory, "settle.out")
    else:
        shutil.copyfile(args.start, start)
    with open(os.path.join(scene_directory, "scene.json")) as file:
        return scene_directory, json.load(file)


def run_case_settings(args, scene, scene_directory):
    """The --set lines that make run_case's drum, law and sample the scene's."""
    steps = args.steps + args.spin_steps
    settings = {
        "Sample/Number of particles": args.n, "Sample/Size ratio": args.alpha,
        "Sample/Number of size classes": args.classes,
        "Sample/Start state": os.path.join(scene_directory, "start.data"),
        "Drum/Diameter": repr(2 * scene["drum_radius"]),
        "Drum/Length": repr(scene["drum_length"]),
        "Drum/Rotations": repr(steps * args.dt / scene["period"]),
        "DEM/Time step": repr(args.dt), "DEM/Normal stiffness": repr(args.kn),
        "DEM/Tangential stiffness": repr(args.kt), "DEM/Normal damping": repr(args.gamma),
        "DEM/Tangential damping": repr(args.gamma), "DEM/Dashpot integration": args.dashpot,
        "DEM/Wall mesh file": os.path.join(scene_directory, "drum.stl"),
        "DEM/Allow time step beyond cluster limits": "true",
        "Output/Interval": repr(steps * args.dt / args.outputs),
    }
    words = []
    for key, value in settings.items():
        words += ["--set", f"{key}={value}"]
    return words


def main():
    args = parse_arguments()
    os.makedirs(args.workdir, exist_ok=True)
    scene_directory, scene = write_scene(args)
    case = os.path.join(REPOSITORY, "cases", f"drum_alpha{args.alpha:g}")
    if not os.path.isdir(case):
        case = os.path.join(REPOSITORY, "cases", "drum_alpha5")
    rows = []
    for threads in args.threads:
        for repeat in range(args.repeats):
            directory = os.path.join(args.workdir, f"engine_{threads}_{repeat}")
            os.makedirs(directory, exist_ok=True)
            run([args.engine, "run", "--scene", os.path.join(scene_directory, "scene.json"),
                 "--data", os.path.join(scene_directory, "start.data"),
                 "--spin-steps", str(args.spin_steps), "--steps", str(args.steps),
                 "--threads", str(threads), "--dashpot", args.dashpot,
                 "--output", "result.json"], directory, "run.out")
            with open(os.path.join(directory, "result.json")) as file:
                rows.append(dict(code="engine", threads=threads,
                                 rate=json.load(file)["particle_steps_per_second"]))
            directory = os.path.join(args.workdir, f"run_case_{threads}_{repeat}")
            shutil.rmtree(directory, ignore_errors=True)
            started = time.monotonic()
            run([args.run_case, case, "--mode", "dem", "--quiet", "--threads", str(threads),
                 "--output", directory] + run_case_settings(args, scene, scene_directory),
                args.workdir, f"run_case_{threads}_{repeat}.out")
            with open(os.path.join(directory, "summary.json")) as file:
                dem = json.load(file)["dem"]
            rows.append(dict(code="run_case", threads=threads,
                             rate=dem["particle_steps_per_second"],
                             process_seconds=time.monotonic() - started,
                             stage_seconds=dem["wall_seconds"]))
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
                if line.startswith("model name")), "")
    table = []
    for threads in args.threads:
        rate = {code: statistics.median(r["rate"] for r in rows
                                        if r["code"] == code and r["threads"] == threads)
                for code in ("engine", "run_case")}
        table.append(dict(threads=threads, engine=rate["engine"], run_case=rate["run_case"],
                          ratio=rate["run_case"] / rate["engine"]))
    result = dict(arguments={k: v for k, v in vars(args).items()}, cpu=cpu, runs=rows,
                  table=table)
    with open(args.output, "w") as file:
        json.dump(result, file, indent=1)
    print(f"run_case against the engine: N = {args.n}, alpha = {args.alpha:g}, k_n = {args.kn:g} "
          f"N/m, dt = {args.dt:g} s, {args.dashpot} dashpots, {args.steps} steps, "
          f"{args.outputs} run_case outputs, {cpu}")
    print("| threads | engine, M particle-steps/s (median) | run_case (median) | run_case / engine |")
    print("| --- | --- | --- | --- |")
    for row in table:
        print(f"| {row['threads']} | {row['engine'] / 1e6:.2f} | {row['run_case'] / 1e6:.2f} | "
              f"{row['ratio']:.2f} |")


if __name__ == "__main__":
    main()
