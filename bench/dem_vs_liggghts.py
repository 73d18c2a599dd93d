#!/usr/bin/env python3
"""Speed of this engine and of LIGGGHTS 3.8 side by side on the reference rotating drum.

Writes the LIGGGHTS scene (in.settle, in.drum, drum.stl, scene.json; the scene of the
project's reference make_scene.py: equal-volume size classes between d_min and alpha d_min,
a drum of length 0.4 d_c filled to 20 %, Fr = 0.25, linear spring-dashpot with tangential
history, absolute damping and the Signorini clip), makes or takes a start state, then turns
the drum in both codes from that state, alternating between them (ours, LIGGGHTS, ours, ...),
and writes one JSON with every measurement, the best LIGGGHTS figure per rank count and the
ratios ours / LIGGGHTS. A ratio counts only if both codes kept every particle and their final
states agree on the mean coordination number within 5 % and the kinetic energy within 10 %;
both final states are measured by the same code (dem_drum_scene analyse).

usage:
  bench/dem_vs_liggghts.py --n 10000 --alpha 5 --start bench/data/flowing_alpha5_n10k.data
  bench/dem_vs_liggghts.py --n 2000 --alpha 2 --start settle-dem --spin-steps 500 --steps 1000
  bench/dem_vs_liggghts.py --smoke --build-dir build      (CI: our engine only, a tiny scene)
"""
import argparse
import datetime
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
D_MIN, DENSITY, GRAVITY, FROUDE, FILLING, ASPECT = 10e-6, 3500.0, 9.81, 0.25, 0.20, 0.4
N_SEGMENTS = 96
TEMPLATE_SEEDS = [15485863, 15485867, 32452843, 32452867, 49979687, 67867967, 86028121, 86028157]
# LIGGGHTS `processors` grids for 2 or more ranks: along the drum axis the bed stays
# balanced whatever it does; along x only while it sits centred.
PROCESSOR_GRIDS = {"y": "1 * 1", "x": "* 1 1"}
COORDINATION_TOLERANCE, KINETIC_ENERGY_TOLERANCE = 0.05, 0.10


def parse_arguments():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=10000, help="number of particles")
    parser.add_argument("--alpha", type=float, default=2.0, help="size ratio d_max / d_min")
    parser.add_argument("--dt", type=float, default=2e-8, help="time step [s]")
    parser.add_argument("--gamma", type=float, default=5e-6,
                        help="gamma_n = gamma_t [N s/m]; the seed's 5e-5 loses particles in "
                             "LIGGGHTS above dt = 1e-8 s")
    parser.add_argument("--kn", type=float, default=100.0, help="normal stiffness [N/m]")
    parser.add_argument("--kt", type=float, default=80.0, help="tangential stiffness [N/m]")
    parser.add_argument("--classes", type=int, default=5, help="number of size classes")
    parser.add_argument("--settle-steps", type=int, default=600000,
                        help="steps of LIGGGHTS' in.settle (--start settle-liggghts)")
    parser.add_argument("--dem-settle-max-steps", type=int,
                        help="step cap of dem_drum_scene settle (--start settle-dem)")
    parser.add_argument("--dem-settle-stiffness-scale", type=float,
                        help="softer springs and a longer step for dem_drum_scene settle "
                             "(0.01: ten times fewer steps; the run's spin-up relaxes the bed)")
    parser.add_argument("--spin-steps", type=int, default=20000,
                        help="untimed steps with the drum turning, before the timed ones")
    parser.add_argument("--steps", type=int, default=20000, help="timed steps")
    parser.add_argument("--start", default="settle-dem",
                        help="settle-liggghts (in.settle), settle-dem (dem_drum_scene settle) or "
                             "a LAMMPS data file of --n particles, e.g. "
                             "bench/data/flowing_alpha5_n10k.data with --n 10000 --alpha 5")
    parser.add_argument("--dem-dashpot", choices=["explicit", "implicit"], default="explicit",
                        help="our dashpot integration: explicit as LIGGGHTS', implicit for "
                             "the seed's damping at the seed's time step")
    parser.add_argument("--threads-list", default="1,2", help="our OpenMP thread counts")
    parser.add_argument("--ranks-list", default="1,2", help="LIGGGHTS MPI rank counts")
    parser.add_argument("--processors", choices=["y", "x", "both"], default="both",
                        help="how LIGGGHTS splits the drum over 2 or more ranks: along the "
                             "drum axis y (processors 1 * 1), along x (* 1 1), or each")
    parser.add_argument("--build-dir", default=os.path.join(REPOSITORY, "build"),
                        help="build folder holding bench/dem_drum_scene")
    parser.add_argument("--liggghts", default="liggghts", help="LIGGGHTS executable")
    parser.add_argument("--workdir", help="folder for scenes and runs (default BUILD_DIR/"
                                          "dem_vs_liggghts, or .../dem_vs_liggghts_smoke)")
    parser.add_argument("--output", help="result JSON (default WORKDIR/result.json)")
    parser.add_argument("--smoke", action="store_true",
                        help="CI check: a 500-particle scene settled by our engine, our engine "
                             "only, a few hundred steps; asserts a sound JSON and no loss")
    args = parser.parse_args()
    if args.smoke:
        # A bed still falling is start enough: the check is that the pieces fit.
        args.n, args.alpha, args.start, args.dem_settle_max_steps = 500, 2.0, "settle-dem", 20000
        args.spin_steps, args.steps, args.threads_list, args.ranks_list = 100, 300, "1", ""
    args.threads = [int(t) for t in args.threads_list.split(",") if t]
    args.ranks = [int(r) for r in args.ranks_list.split(",") if r]
    if args.workdir is None:
        args.workdir = os.path.join(args.build_dir,
                                    "dem_vs_liggghts_smoke" if args.smoke else "dem_vs_liggghts")
    args.workdir = os.path.abspath(args.workdir)
    args.output = os.path.abspath(args.output or os.path.join(args.workdir, "result.json"))
    args.dem_drum_scene = os.path.join(os.path.abspath(args.build_dir), "bench", "dem_drum_scene")
    return args


# ---------------------------------------------------------------------------------------
# The LIGGGHTS scene, number for number as the reference make_scene.py writes it.

def scene_numbers(args):
    d_max = args.alpha * D_MIN
    diameters = [D_MIN + (d_max - D_MIN) * i / (args.classes - 1) for i in range(args.classes)]
    weights = [d ** -3 for d in diameters]
    fractions = [w / sum(weights) for w in weights]  # number fractions, equal volume per class
    solid = sum(args.n * p * math.pi / 6 * d ** 3 for p, d in zip(fractions, diameters))
    # the bulk at 0.6 solid fraction fills 20 % of a drum whose length is 0.4 d_c
    radius = (solid / 0.6 / (FILLING * math.pi * ASPECT * 2)) ** (1 / 3)
    omega = math.sqrt(FROUDE * GRAVITY / (2 * radius))
    return dict(n=args.n, alpha=args.alpha, d_classes=diameters, number_fractions=fractions,
                drum_radius=radius, drum_length=ASPECT * 2 * radius, omega=omega,
                period=2 * math.pi / omega, dt=args.dt, kn=args.kn, kt=args.kt,
                gamma_n=args.gamma, gamma_t=args.gamma, mu=0.5, rho=DENSITY, g=GRAVITY,
                settle_steps=args.settle_steps, spin_steps=args.spin_steps,
                timed_steps=args.steps, drum_axis="y", gravity="-z",
                wall="96-segment triangulated shell with end caps, turning")


def write_stl(path, radius, length):
    """The drum's shell along y and two triangle fans as end caps; all of it turns."""
    point = lambda angle, y: (radius * math.cos(angle), y, radius * math.sin(angle))
    triangles = []
    y0, y1 = -length / 2, length / 2
    for i in range(N_SEGMENTS):
        a0, a1 = 2 * math.pi * i / N_SEGMENTS, 2 * math.pi * (i + 1) / N_SEGMENTS
        triangles += [(point(a0, y0), point(a1, y0), point(a1, y1)),
                      (point(a0, y0), point(a1, y1), point(a0, y1))]
        triangles += [((0, y0, 0), point(a1, y0), point(a0, y0)),
                      ((0, y1, 0), point(a0, y1), point(a1, y1))]
    with open(path, "w") as f:
        f.write("solid drum\n")
        for triangle in triangles:
            f.write(" facet normal 0 0 0\n  outer loop\n")
            for vertex in triangle:
                f.write("   vertex %.9e %.9e %.9e\n" % vertex)
            f.write("  endloop\n endfacet\n")
        f.write("endsolid drum\n")


def common_block(processors):
    return f"""atom_style granular
processors {processors}
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
"""


def contact_block(scene):
    n_types = len(scene["d_classes"])
    pairs = lambda value: " ".join([str(value)] * (n_types * n_types))
    return f"""neighbor {0.3 * D_MIN} bin
neigh_modify delay 0
fix m1 all property/global kn peratomtypepair {n_types} {pairs(scene["kn"])}
fix m2 all property/global kt peratomtypepair {n_types} {pairs(scene["kt"])}
fix m3 all property/global gamman_abs peratomtypepair {n_types} {pairs(scene["gamma_n"])}
fix m4 all property/global gammat_abs peratomtypepair {n_types} {pairs(scene["gamma_t"])}
fix m5 all property/global coefficientFriction peratomtypepair {n_types} {pairs(scene["mu"])}
pair_style gran model hooke/stiffness tangential history absolute_damping on limitForce on
pair_coeff * *
timestep {scene["dt"]}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix cad all mesh/surface file drum.stl type 1
fix walls all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 meshes cad absolute_damping on limitForce on
"""


def settle_input(scene, processors):
    radius, length, n_types = scene["drum_radius"], scene["drum_length"], len(scene["d_classes"])
    templates = "".join(
        f"fix pts{i+1} all particletemplate/sphere {seed} atom_type {i+1} density constant "
        f"{DENSITY} radius constant {d/2} volume_limit 1e-22\n"
        for i, (d, seed) in enumerate(zip(scene["d_classes"], TEMPLATE_SEEDS[:n_types])))
    # particledistribution/discrete weights are mass fractions: equal volume per class, one density
    templates += "fix pdd1 all particledistribution/discrete 67867979 %d %s\n" % (
        n_types, " ".join(f"pts{i+1} {1.0/n_types}" for i in range(n_types)))
    return (common_block(processors)
            + f"""region domain block {-1.05*radius} {1.05*radius} {-0.55*length} {0.55*length} {-1.05*radius} {1.05*radius} units box
create_box {n_types} domain
""" + contact_block(scene) + templates
            + f"""region insreg cylinder y 0 0 {0.93*radius} {-0.45*length} {0.45*length} units box volume_limit 1e-22
fix ins all insert/pack seed 86028121 distributiontemplate pdd1 vel constant 0. 0. 0. insert_every once overlapcheck yes all_in yes particles_in_region {scene["n"]} region insreg
fix integr all nve/sphere
thermo_style custom step atoms ke cpu
thermo 10000
thermo_modify lost ignore norm no
run {scene["settle_steps"]}
write_data settled.data
""")


def drum_input(scene, processors, start):
    return (common_block(processors) + f"read_data {start}\n" + contact_block(scene)
            + f"""fix integr all nve/sphere
thermo_style custom step atoms ke cpu
thermo 10000
thermo_modify lost ignore norm no
fix rot all move/mesh mesh cad rotate origin 0. 0. 0. axis 0. 1. 0. period {scene["period"]}
run {scene["spin_steps"]}
# timed segment: particle-steps per second = atoms * steps / loop time; the
# coordination number (2 x touching pairs / N) sampled every {COORDINATION_INTERVAL} steps
compute contacts all contact/atom
compute contact_sum all reduce sum c_contacts
thermo_style custom step atoms ke c_contact_sum cpu
thermo {COORDINATION_INTERVAL}
thermo_modify lost ignore norm no
run {scene["timed_steps"]}
write_data final.data
""")


def write_scene(directory, args):
    os.makedirs(directory, exist_ok=True)
    scene = scene_numbers(args)
    write_stl(os.path.join(directory, "drum.stl"), scene["drum_radius"], scene["drum_length"])
    with open(os.path.join(directory, "in.settle"), "w") as f:
        f.write(settle_input(scene, PROCESSOR_GRIDS["y"]))
    with open(os.path.join(directory, "in.drum"), "w") as f:
        f.write(drum_input(scene, PROCESSOR_GRIDS["y"], "start.data"))
    with open(os.path.join(directory, "scene.json"), "w") as f:
        json.dump(scene, f, indent=1)
    return scene


# ---------------------------------------------------------------------------------------
# Running the codes.

def refuse(message):
    """Bad input: the message, and exit status 2."""
    print(message, file=sys.stderr)
    sys.exit(2)


def run_command(command, directory, log_name):
    """Runs command in directory with its output in log_name; the output's tail if it fails."""
    with open(os.path.join(directory, log_name), "w") as log:
        status = subprocess.run(command, cwd=directory, stdout=log, stderr=subprocess.STDOUT).returncode
    if status == 0:
        return None
    with open(os.path.join(directory, log_name)) as log:
        return "exit status %d: %s" % (status, log.read()[-2000:])


def analyse(args, data_file):
    output = subprocess.run([args.dem_drum_scene, "analyse", "--data", data_file],
                            check=True, capture_output=True, text=True).stdout
    return json.loads(output)


def atoms_in_header(data_file):
    with open(data_file) as f:
        next(f)
        for line in f:
            words = line.split("#")[0].split()
            if len(words) == 2 and words[1] == "atoms":
                return int(words[0])
            if words and not re.match(r"^[-+0-9.]", words[0]):
                break
    refuse(f"{data_file}: no 'N atoms' line in its header")


def make_start(args, scene_directory):
    """Makes scene_directory/start.data as --start says."""
    start = os.path.join(scene_directory, "start.data")
    if args.start == "settle-dem":
        command = [args.dem_drum_scene, "settle", "--scene", "scene.json", "--output",
                   "start.data", "--threads", str(max(args.threads or [1]))]
        if args.dem_settle_max_steps:
            command += ["--max-steps", str(args.dem_settle_max_steps)]
        if args.dem_settle_stiffness_scale:
            command += ["--stiffness-scale", str(args.dem_settle_stiffness_scale)]
        error = run_command(command, scene_directory, "settle.out")
    elif args.start == "settle-liggghts":
        if not shutil.which(args.liggghts):
            refuse(f"--start settle-liggghts needs LIGGGHTS, and '{args.liggghts}' is absent")
        error = run_command([args.liggghts, "-in", "in.settle"], scene_directory, "settle.out")
        if error is None:
            shutil.copyfile(os.path.join(scene_directory, "settled.data"), start)
    else:
        if not os.path.isfile(args.start):
            refuse(f"--start {args.start}: no such file (nor settle-dem or settle-liggghts)")
        shutil.copyfile(args.start, start)
        error = None
    if error:
        sys.exit(f"making the start state ({args.start}) failed: {error}")
    if atoms_in_header(start) != args.n:
        refuse(f"the start state {args.start} holds {atoms_in_header(start)} particles, "
               f"not --n {args.n}: the drum would not fit it")
    return start


def run_dem(args, scene_directory, threads, label):
    directory = os.path.join(args.workdir, label)
    os.makedirs(directory, exist_ok=True)
    error = run_command([args.dem_drum_scene, "run", "--scene",
                         os.path.join(scene_directory, "scene.json"),
                         "--data", os.path.join(scene_directory, "start.data"),
                         "--spin-steps", str(args.spin_steps), "--steps", str(args.steps),
                         "--threads", str(threads), "--output", "result.json",
                         "--write-data", "final.data", "--dashpot", args.dem_dashpot],
                        directory, "run.out")
    measurement = dict(code="dem", threads=threads, directory=directory)
    if error:
        return dict(measurement, error=error)
    with open(os.path.join(directory, "result.json")) as f:
        result = json.load(f)
    measurement.update({key: result[key] for key in (
        "wall_seconds", "particle_steps_per_second", "lost_particles", "coordination",
        "mean_coordination",
        "kinetic_energy", "particle_contacts", "neighbor_rebuilds", "engine")})
    # As LIGGGHTS counts them: the particles still in the drum.
    measurement.update(n_start=result["n"], n=result["n"] - result["lost_particles"])
    return measurement


# Steps between samples of the coordination number, in both codes (dem_drum_scene's
# coordination_interval).
COORDINATION_INTERVAL = 1000


def mean_coordination(log, atoms):
    """The mean of LIGGGHTS' sampled coordination numbers over the timed run (the last
    thermo table of log.liggghts, less its first row, the state before the run)."""
    table = log.rsplit("c_contact_sum", 1)[-1].split("Loop time", 1)[0]
    rows = [line.split() for line in table.split("\n")[1:]]
    sums = [float(row[3]) for row in rows if len(row) == 5 and row[0].isdigit()][1:]
    return sum(sums) / len(sums) / atoms if sums else float("nan")


LOOP_TIME = re.compile(r"Loop time of ([-+.eE0-9]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def run_liggghts(args, scene, scene_directory, ranks, split, label):
    directory = os.path.join(args.workdir, label)
    os.makedirs(directory, exist_ok=True)
    shutil.copyfile(os.path.join(scene_directory, "drum.stl"), os.path.join(directory, "drum.stl"))
    with open(os.path.join(directory, "in.drum"), "w") as f:
        f.write(drum_input(scene, PROCESSOR_GRIDS[split or "y"],
                           os.path.join(scene_directory, "start.data")))
    for stale in ("log.liggghts", "final.data"):
        if os.path.exists(os.path.join(directory, stale)):
            os.remove(os.path.join(directory, stale))
    # -screen none crashes LIGGGHTS 3.8 while it reads the mesh: the screen goes to a file.
    command = [args.liggghts, "-in", "in.drum"]
    if ranks > 1:
        command = ["mpirun", "--allow-run-as-root", "-np", str(ranks)] + command
    measurement = dict(code="liggghts", ranks=ranks, split=split,
                       processors=PROCESSOR_GRIDS[split] if split else None, directory=directory)
    error = run_command(command, directory, "screen.out")
    if error:
        return dict(measurement, error=error)
    with open(os.path.join(directory, "log.liggghts")) as f:
        log = f.read()
    loops = LOOP_TIME.findall(log)
    if not loops:
        return dict(measurement, error="no 'Loop time' in log.liggghts")
    seconds, _, steps, atoms = loops[-1]
    try:
        final = analyse(args, os.path.join(directory, "final.data"))
    except subprocess.CalledProcessError as failure:
        return dict(measurement, error=f"analysis of final.data failed: {failure.stderr}")
    measurement.update(
        version=log.split("\n", 1)[0], n_start=scene["n"], n=int(atoms),
        wall_seconds=float(seconds),
        particle_steps_per_second=int(atoms) * int(steps) / float(seconds),
        lost_particles=scene["n"] - final["n"], coordination=final["coordination"],
        mean_coordination=mean_coordination(log, int(atoms)),
        kinetic_energy=final["kinetic_energy"], particle_contacts=final["particle_contacts"])
    return measurement


def configurations(args):
    """Ours and LIGGGHTS' runs, alternating: ours, LIGGGHTS, ours, ..., our thread counts
    repeated while LIGGGHTS configurations remain."""
    ours = [("dem", t, None) for t in args.threads]
    theirs = []
    if args.liggghts_available:
        splits = ["y", "x"] if args.processors == "both" else [args.processors]
        for r in args.ranks:
            theirs += [("liggghts", 1, None)] if r == 1 else [("liggghts", r, s) for s in splits]
    order = []
    for k in range(max(len(ours), len(theirs))):
        if ours:
            order.append(ours[k % len(ours)])
        if k < len(theirs):
            order.append(theirs[k])
    return order


# ---------------------------------------------------------------------------------------
# The comparison.

def relative_difference(ours, theirs):
    return abs(ours / theirs - 1) if theirs else None


def best(measurements, code, count_key, count):
    runs = [m for m in measurements
            if m["code"] == code and m[count_key] == count and "error" not in m]
    return max(runs, key=lambda m: m["particle_steps_per_second"]) if runs else None


def ratios(args, measurements):
    result = []
    for threads in args.threads:
        ours, theirs = best(measurements, "dem", "threads", threads), \
            best(measurements, "liggghts", "ranks", threads)
        if not ours or not theirs:
            continue
        checks = dict(
            dem_kept_every_particle=ours["lost_particles"] == 0,
            liggghts_kept_every_particle=theirs["lost_particles"] == 0,
            coordination_difference=relative_difference(ours["mean_coordination"],
                                                        theirs["mean_coordination"]),
            final_coordination_difference=relative_difference(ours["coordination"],
                                                              theirs["coordination"]),
            kinetic_energy_difference=relative_difference(ours["kinetic_energy"],
                                                          theirs["kinetic_energy"]))
        within = lambda difference, tolerance: difference is not None and difference <= tolerance
        counts = (checks["dem_kept_every_particle"] and checks["liggghts_kept_every_particle"]
                  and within(checks["coordination_difference"], COORDINATION_TOLERANCE)
                  and within(checks["kinetic_energy_difference"], KINETIC_ENERGY_TOLERANCE))
        result.append(dict(
            name=f"{threads} thread(s) vs the best {threads}-rank LIGGGHTS",
            dem_threads=threads, liggghts_ranks=threads, liggghts_split=theirs["split"],
            dem_particle_steps_per_second=ours["particle_steps_per_second"],
            liggghts_particle_steps_per_second=theirs["particle_steps_per_second"],
            ratio=ours["particle_steps_per_second"] / theirs["particle_steps_per_second"],
            counts=counts, checks=checks))
    return result


def machine():
    lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout if shutil.which(
        "lscpu") else ""
    model = re.search(r"^Model name:\s*(.+)$", lscpu, re.M)
    commit = subprocess.run(["git", "-C", REPOSITORY, "describe", "--always", "--dirty"],
                            capture_output=True, text=True).stdout.strip()
    return dict(cpu=model.group(1) if model else platform.processor(), cores=os.cpu_count(),
                host=platform.node(), date=datetime.datetime.now().astimezone().isoformat(),
                commit=commit or None)


def smoke_check(result):
    """Asserts what CI needs of a smoke run; exits non-zero otherwise."""
    runs = result["measurements"]
    problems = [f"{m['directory']}: {m['error']}" for m in runs if "error" in m]
    for m in runs:
        if "error" in m:
            continue
        if not (m["particle_steps_per_second"] > 0 and m["n"] == result["scene"]["n"]):
            problems.append(f"{m['directory']}: implausible measurement {m}")
        if m["lost_particles"] != 0:
            problems.append(f"{m['directory']}: lost {m['lost_particles']} particles")
        # The same analysis from the data file our run wrote: the file holds every bit.
        again = m["from_final_data"]
        if again["coordination"] != m["coordination"] or \
                again["kinetic_energy"] != m["kinetic_energy"]:
            problems.append(f"{m['directory']}: final.data measures {again}, the run {m}")
    if not runs:
        problems.append("no measurement")
    if problems:
        sys.exit("smoke check failed:\n" + "\n".join(problems))


def main():
    args = parse_arguments()
    if not os.access(args.dem_drum_scene, os.X_OK):
        refuse(f"{args.dem_drum_scene} not found: build it (cmake --build BUILD --target "
               f"dem_drum_scene) and pass --build-dir BUILD")
    args.liggghts_available = not args.smoke and shutil.which(args.liggghts) is not None
    notes = []
    if args.smoke:
        notes.append("smoke run: our engine only")
    elif not args.liggghts_available:
        notes.append(f"LIGGGHTS ('{args.liggghts}') not found: our engine only, no ratios")
    if args.liggghts_available and any(r > 1 for r in args.ranks) and not shutil.which("mpirun"):
        notes.append("mpirun not found: LIGGGHTS on 1 rank only")
        args.ranks = [r for r in args.ranks if r == 1]

    started = machine()
    scene_directory = os.path.join(args.workdir, "scene")
    scene = write_scene(scene_directory, args)
    make_start(args, scene_directory)

    measurements = []
    for code, count, split in configurations(args):
        label = f"{code}_{count}{'_' + split if split else ''}_{len(measurements)}"
        print(f"running {label} ...", file=sys.stderr, flush=True)
        if code == "dem":
            measurement = run_dem(args, scene_directory, count, label)
            if "error" not in measurement:
                measurement["from_final_data"] = analyse(
                    args, os.path.join(measurement["directory"], "final.data"))
        else:
            measurement = run_liggghts(args, scene, scene_directory, count, split, label)
        measurement["order"] = len(measurements)
        measurements.append(measurement)
        print(json.dumps({k: measurement.get(k) for k in (
            "particle_steps_per_second", "lost_particles", "coordination", "kinetic_energy",
            "error")}), file=sys.stderr, flush=True)

    result = dict(
        command=sys.argv, machine=started,
        finished=datetime.datetime.now().astimezone().isoformat(), notes=notes, scene=scene, start=args.start,
        measurements=measurements,
        best_dem={str(t): best(measurements, "dem", "threads", t) for t in args.threads},
        best_liggghts={str(r): best(measurements, "liggghts", "ranks", r) for r in args.ranks}
        if args.liggghts_available else {},
        ratios=ratios(args, measurements),
        tolerances=dict(coordination=COORDINATION_TOLERANCE,
                        kinetic_energy=KINETIC_ENERGY_TOLERANCE))
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    with open(args.output + ".tmp", "w") as f:
        json.dump(result, f, indent=1)
    os.replace(args.output + ".tmp", args.output)
    if args.smoke:
        with open(args.output) as f:
            smoke_check(json.load(f))
    print(json.dumps(dict(output=args.output, ratios=[
        {k: r[k] for k in ("name", "ratio", "counts")} for r in result["ratios"]]), indent=1))


if __name__ == "__main__":
    main()
