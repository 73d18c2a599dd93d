#!/usr/bin/python3
"""Speed against accuracy on one drum: a matrix of fidelities, each run's wall
time and the error of its segregation outcomes against the highest-fidelity
run, the table (CSV and Markdown) and the chart with its Pareto front.

Every run is `run_case` on one thread, in WORKDIR/alpha<a>/<name>/; a run whose
folder holds a run.json of the same command and a finished summary.json is
not run again, so that the study can be extended and re-analysed
(--analyse-only). The matrix (docs/speed_accuracy.md):

  DEM, around the baseline (the ci preset's contact law, 100x softer than
  the seed's with damping scaled by sqrt(k) so that every pair keeps its
  damping ratio and restitution, dt at 0.70 of the tangential-spring limit
  of a 12-contact cluster; mesh wall; skin 0.3 d_min; 1,000 particles):
  random seeds (the run-to-run spread), stiffness 10x and 100x (the seed's)
  at the same fraction of the limit, the seed's own dt, explicit dashpots
  at 0.8 of their limit, the analytic wall, a periodic axial slice instead
  of the lateral walls, the neighbour skin, the number of particles.
  Coarse-graining width: the fit stage on the baseline's snapshots.
  Continuum (from the fit of the baseline, with its kinematic S and A):
  mesh refinement, element degree, time step, 3-D, analytic flowing-layer
  kinematics.

Errors, all against the reference run (the seed's stiffness; for the
number of particles, which changes the drum, against the largest N):
  zone shares n^r (zone D) and n^a (zones A, B, C, where both runs have
  them) as means over the quarter rotation before each of --at rotations, in
  percentage points, the largest over zones and rotations (the chart's
  error); the radial segregation index's curve, rms difference over the
  span both cover, relative to the reference's rms; the concentration
  fields' error, the rms over the bed of c_k - c_k(reference) at the
  snapshot nearest each of --at, the largest over classes and rotations
  (each DEM run's fields from a fit run on its snapshots, fields_<name>;
  a continuum run's from its continuum/fields_on_grid.h5).
"""

import argparse
import concurrent.futures
import csv
import json
import math
import os
import pathlib
import subprocess
import sys
import time

import numpy

# The ci preset's contact law and dt (cases/*/presets/ci.prm) and its
# scaling: k = k_seed s, gamma = gamma_seed sqrt(s), dt = dt_ci / sqrt(s / 0.01).
SEED_STIFFNESS = (100.0, 80.0)
SEED_DAMPING = 5e-5
CI_TIME_STEP = 4e-7
CI_SCALE = 0.01


def contact_law(scale, time_step_factor=1.0):
    """--set assignments of the seed's law scaled by @p scale in stiffness."""
    k_n, k_t = SEED_STIFFNESS
    gamma = SEED_DAMPING * math.sqrt(scale)
    dt = CI_TIME_STEP / math.sqrt(scale / CI_SCALE) * time_step_factor
    return [f"DEM/Normal stiffness={k_n * scale:.6g}",
            f"DEM/Tangential stiffness={k_t * scale:.6g}",
            f"DEM/Normal damping={gamma:.6g}", f"DEM/Tangential damping={gamma:.6g}",
            f"DEM/Time step={dt:.6g}"]


def dem_matrix(rotations, particles, seeds, scales, sizes):
    """The DEM runs: (name, group, value, --set assignments)."""
    common = [f"Drum/Rotations={rotations}", f"Sample/Number of particles={particles}",
              "Output/Snapshots per rotation=4"]
    baseline = common + contact_law(CI_SCALE)
    # The costliest first after the baseline: the run_all queue is in this order.
    runs = [(f"seed_{seeds[0]}", "random seed", seeds[0],
             baseline + [f"Sample/Random seed={seeds[0]}"])]
    for scale in sorted(scales, reverse=True):
        if scale != CI_SCALE:
            runs.append((f"stiffness_{scale:g}", "contact stiffness / seed's", scale,
                         common + contact_law(scale)))
    # Explicit dashpots at 0.8 of the tangential-dashpot limit
    # 2 (2/7) m*/gamma_t of the smallest pair (1.05e-7 s at the ci damping).
    runs.append(("explicit_dashpots", "dashpots", "explicit",
                 common + contact_law(CI_SCALE, 0.8 * 1.05e-7 / CI_TIME_STEP) +
                 ["DEM/Dashpot integration=explicit"]))
    # The seed's own dt, 1e-7 s at its stiffness (2.5x the dt above).
    runs.append(("seed_time_step", "the seed's dt at its stiffness", 1e-7,
                 common + contact_law(1.0, 1e-7 / (CI_TIME_STEP / 10))))
    for n in sorted(sizes, reverse=True):
        if n != particles:
            runs.append((f"particles_{n}", "particles", n,
                         [a for a in baseline if not a.startswith("Sample/Number")] +
                         [f"Sample/Number of particles={n}"]))
    for seed in seeds[1:]:
        runs.append((f"seed_{seed}", "random seed", seed,
                     baseline + [f"Sample/Random seed={seed}"]))
    runs.append(("analytic_wall", "wall model", "analytic",
                 baseline + ["DEM/Wall model=analytic"]))
    runs.append(("periodic_slice", "axial boundary", "periodic",
                 baseline + ["DEM/Axial boundary=periodic"]))
    for skin in (0.1, 1.0):
        runs.append((f"skin_{skin:g}", "neighbour skin [d_min]", skin,
                     baseline + [f"DEM/Neighbour skin={skin:g}"]))
    return runs


def fit_matrix(widths, rotations):
    """The fit runs on the baseline's snapshots: (name, group, value, sets)."""
    return [(f"fit_width_{w:g}", "coarse-graining width [dbar]", w,
             [f"Drum/Rotations={rotations}", "Continuum/Model coefficients=kinematic fit",
              f"Coarse graining/Width={w:g}", "Continuum/Output interval=0.0625"])
            for w in widths]


def fields_name(name):
    """The folder of the fit run that coarse-grains DEM run @p name."""
    return f"fields_{name}"


def fields_run_of(name, rotations):
    """The fit run that coarse-grains DEM run @p name (the fit stage's
    fields/cross_section.h5; its coarse mesh keeps the continuum cheap)."""
    return (fields_name(name), "fields of a DEM run", name,
            [f"Drum/Rotations={rotations}", "Continuum/Model coefficients=kinematic fit",
             "Continuum/Mesh refinements=2"])


def continuum_matrix():
    """The continuum runs from the baseline fit: (name, group, value, sets)."""
    runs = []
    for refinements in (2, 3, 4, 5):
        runs.append((f"refinements_{refinements}", "continuum mesh refinements", refinements,
                     [f"Continuum/Mesh refinements={refinements}"]))
    for refinements in (3, 4):
        runs.append((f"degree_2_refinements_{refinements}", "continuum degree 2, refinements",
                     refinements, [f"Continuum/Mesh refinements={refinements}",
                                   "Continuum/Element degree=2"]))
    for dt in (0.005, 0.01, 0.05, 0.1):
        runs.append((f"time_step_{dt:g}", "continuum time step [periods]", dt,
                     [f"Continuum/Time step={dt:g}"]))
    for refinements in (2, 3):
        runs.append((f"three_d_refinements_{refinements}", "continuum 3-D, refinements",
                     refinements, ["Continuum/Dimension=3",
                                   f"Continuum/Mesh refinements={refinements}"]))
    runs.append(("flowing_layer", "continuum kinematics", "flowing layer",
                 ["Continuum/Kinematics=flowing layer"]))
    return runs


class Study:
    def __init__(self, arguments, alpha):
        self.arguments = arguments
        self.alpha = alpha
        self.case = arguments.cases / f"drum_alpha{alpha}"
        self.folder = arguments.workdir / f"alpha{alpha}"

    def command(self, mode, name, sets, source=None):
        line = [str(self.arguments.run_case), str(self.case), "--mode", mode, "--preset", "ci",
                "--quiet", "--threads", "1", "--output", str(self.folder / name)]
        if source:
            line += ["--from", str(self.folder / source)]
        for assignment in sets:
            line += ["--set", assignment]
        return line

    def run(self, kind, name, group, value, line):
        """Runs @p line unless its folder already holds this command's result."""
        record = run_once(line, self.folder / name,
                          {"name": name, "kind": kind, "group": group, "value": value,
                           "cores": 1, "machine": os.uname().nodename})
        print(f"alpha {self.alpha} {name}: exit {record['exit_status']}, "
              f"{record['wall_seconds']:.0f} s", file=sys.stderr, flush=True)
        return record

    def run_dem(self, name, group, value, line):
        """The DEM run, then (but for the baseline, whose fits coarse-grain
        it, and the other drums of the particle numbers) its fields run."""
        record = self.run("dem", name, group, value, line)
        if record["exit_status"] == 0 and group != "particles" and name != self.baseline:
            fields, fields_group, source, sets = fields_run_of(name, self.arguments.rotations)
            self.run("fields", fields, fields_group, source,
                     self.command("fit", fields, sets, name))
        return record

    @property
    def baseline(self):
        return f"seed_{self.arguments.seeds[0]}"

    @property
    def base_fit(self):
        """The fit on the baseline's snapshots that the continuum runs start from."""
        return f"fit_width_{self.arguments.widths[0]:g}"

    def fields_file(self, record):
        """The concentration fields of a run: a DEM run's from its fields run
        (the baseline's from its first fit), a fit or continuum run's from
        its continuum; None for the particle numbers' other drums."""
        if record["kind"] == "dem":
            if record["group"] == "particles":
                return None
            name = record["name"]
            fields = self.base_fit if name == self.baseline else fields_name(name)
            return self.folder / fields / "fields" / "cross_section.h5"
        return self.folder / record["name"] / "continuum" / "fields_on_grid.h5"


def run_once(line, folder, fields=None):
    """Runs @p line with its output in @p folder, unless the folder's
    run.json records the same command (perhaps of another build of
    run_case) and the run wrote its summary.json; returns that record:
    @p fields, the command, exit status, wall and CPU seconds. A run it
    does run replaces whatever run the folder held (--overwrite)."""
    record_file = folder / "run.json"
    if record_file.exists():
        record = json.loads(record_file.read_text())
        if record["command"][1:] == line[1:] and (folder / "summary.json").exists():
            return record
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "run.log", "w") as log:
        started = time.monotonic()
        process = subprocess.Popen(line + ["--overwrite"], stdout=log, stderr=subprocess.STDOUT)
        # The child's own CPU time: on a shared machine it is what the run
        # costs, where the wall time also counts the others.
        _, wait_status, usage = os.wait4(process.pid, 0)
        wall = time.monotonic() - started
    record = dict(fields or {}, command=line,
                  exit_status=os.waitstatus_to_exitcode(wait_status), wall_seconds=wall,
                  cpu_seconds=usage.ru_utime + usage.ru_stime,
                  finished_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
    temporary = record_file.with_suffix(".tmp")
    temporary.write_text(json.dumps(record, indent=1) + "\n")
    temporary.replace(record_file)
    return record


def coefficients_of(fit_folder):
    """The kinematic S (as C = S / d_min) and A of a fit run, as --set lines."""
    summary = json.loads((fit_folder / "summary.json").read_text())
    kinematic = summary["fit"]["kinematic"]
    d_min = summary["parameters"]["Sample"]["Minimum diameter"]
    return ["Continuum/Model coefficients=case",
            f"Continuum/Segregation coefficient={kinematic['segregation_length_m'] / d_min:.6g}",
            f"Continuum/Diffusion coefficient={kinematic['diffusion_coefficient']:.6g}"]


def dem_runs(study):
    """The DEM matrix of @p study as (name, group, value, command)."""
    a = study.arguments
    return [(name, group, value, study.command("dem", name, sets))
            for name, group, value, sets in dem_matrix(a.rotations, a.particles, a.seeds,
                                                       a.scales, a.sizes)
            if not a.spread_only or group == "random seed"]


def after_the_baseline(study, pool, pending):
    """The fits on the baseline's snapshots, then the continuum runs on the
    first fit (with its kinematic S and A), each submitted once what it
    reads exists."""
    a = study.arguments
    baseline, base_fit = study.baseline, study.base_fit

    def continuum_runs(_):
        coefficients = coefficients_of(study.folder / base_fit)
        for name, group, value, sets in continuum_matrix():
            line = study.command("continuum", name,
                                 coefficients + [f"Drum/Rotations={a.rotations}",
                                                 "Continuum/Output interval=0.0625"] + sets,
                                 base_fit)
            pending.append(pool.submit(study.run, "continuum", name, group, value, line))

    for name, group, value, sets in fit_matrix(a.widths, a.rotations):
        future = pool.submit(study.run, "fit", name, group, value,
                             study.command("fit", name, sets, baseline))
        pending.append(future)
        if name == base_fit:
            future.add_done_callback(continuum_runs)


# --- analysis -------------------------------------------------------------

ZONES = ("zone_D", "zone_A", "zone_B", "zone_C")


def read_dem_series(folder):
    """rotations and the zone shares and radial index of observables.csv."""
    with open(folder / "observables.csv") as table:
        header = table.readline().lstrip("# ").strip().split(", ")
        rows = [list(map(float, line.split(","))) for line in table if line.strip()]
    column = {name.split(" [")[0]: i for i, name in enumerate(header)}
    series = {"rotations": [r[column["rotations"]] for r in rows],
              "radial_index": [r[column["radial segregation index"]] for r in rows]}
    for zone in ZONES:
        series[zone] = [r[column[zone.replace("_", " ")]] for r in rows]
    return series


def read_continuum_series(folder, start):
    """The same from continuum/zone_shares.csv, on the DEM's time axis."""
    with open(folder / "continuum" / "zone_shares.csv") as table:
        rows = list(csv.DictReader(table))
    series = {"rotations": [start + float(r["rotations"]) for r in rows],
              "radial_index": [float(r["radial_segregation_index"]) for r in rows]}
    for zone in ZONES:
        if f"{zone}_share" in rows[0]:
            series[zone] = [float(r[f"{zone}_share"]) for r in rows]
    return series


def window_mean(series, key, at, width=0.25):
    """Mean of series[key] over (at - width, at], or the value nearest at."""
    values = [v for r, v in zip(series["rotations"], series[key]) if at - width < r <= at + 1e-9]
    if values:
        return sum(values) / len(values)
    nearest = min(range(len(series["rotations"])), key=lambda i: abs(series["rotations"][i] - at))
    return series[key][nearest]


def interpolate(series, key, at):
    x, y = series["rotations"], series[key]
    for i in range(1, len(x)):
        if x[i] >= at:
            f = (at - x[i - 1]) / (x[i] - x[i - 1])
            return y[i - 1] + f * (y[i] - y[i - 1])
    return y[-1]


def errors_against(series, reference, at):
    """Largest zone-share difference [pp] over zones and the rotations @p at,
    per zone, and the radial index curve's relative rms difference."""
    per_zone = {}
    for zone in ZONES:
        if zone in series and zone in reference:
            per_zone[zone] = max(100 * abs(window_mean(series, zone, r) -
                                           window_mean(reference, zone, r)) for r in at)
    low = max(series["rotations"][0], reference["rotations"][0], 0.25)
    high = min(series["rotations"][-1], reference["rotations"][-1])
    points = [low + (high - low) * i / 40 for i in range(41)]
    difference = [interpolate(series, "radial_index", t) - interpolate(reference, "radial_index", t)
                  for t in points]
    scale = [interpolate(reference, "radial_index", t) for t in points]
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v))
    return {"zone_error_pp": max(per_zone.values()), "zone_errors_pp": per_zone,
            "radial_index_relative_rms": rms(difference) / rms(scale)}


def read_concentrations(path):
    """The snapshots of a fields file (fields/cross_section.h5 or
    continuum/fields_on_grid.h5) in time order, each as (rotations, c_k at
    the nodes [classes x nodes], volume fraction at the nodes or None)."""
    import h5py

    snapshots = []
    with h5py.File(path, "r") as fields:
        for name, group in fields.items():
            if not name.startswith("snapshot_"):
                continue
            classes = sorted((k for k in group if k.startswith("concentration_class_")),
                             key=lambda k: int(k.rsplit("_", 1)[1]))
            fraction = group["volume_fraction"][...].ravel() if "volume_fraction" in group else None
            snapshots.append((float(group.attrs["rotations"]),
                              numpy.array([group[k][...].ravel() for k in classes]), fraction))
    return sorted(snapshots, key=lambda snapshot: snapshot[0])


def field_error(fields, reference, at, bed_fraction=0.3, tolerance=0.125):
    """The largest, over classes and the reference's snapshots nearest the
    rotations @p at, of the rms over the bed of c_k - c_k(reference), the
    other's snapshot being the one nearest in time. The bed is where the
    reference's volume fraction (and the other's, where it has one) is at
    least @p bed_fraction, and the other's c_k are finite. None where the
    grids differ or no snapshot lies within @p tolerance rotations."""
    def nearest(snapshots, rotations):
        best = min(snapshots, key=lambda snapshot: abs(snapshot[0] - rotations))
        return best if abs(best[0] - rotations) <= tolerance else None

    largest = None
    for rotations in at:
        ours = nearest(reference, rotations)
        theirs = nearest(fields, ours[0]) if ours else None
        if theirs is None or theirs[1].shape != ours[1].shape:
            return None
        bed = (ours[2] >= bed_fraction) & numpy.isfinite(theirs[1]).all(axis=0)
        if theirs[2] is not None:
            bed &= theirs[2] >= bed_fraction
        difference = theirs[1][:, bed] - ours[1][:, bed]
        rms = float(numpy.sqrt((difference ** 2).mean(axis=1)).max())
        largest = rms if largest is None else max(largest, rms)
    return largest


def field_errors(study, at):
    """field_error(record, reference) of two runs of @p study, from their
    fields files (each read once); None where either has none."""
    cache = {}

    def fields_of(record):
        path = study.fields_file(record)
        if path is None or not path.exists():
            return None
        if path not in cache:
            cache[path] = read_concentrations(path)
        return cache[path]

    def between(record, reference):
        fields, reference_fields = fields_of(record), fields_of(reference)
        return field_error(fields, reference_fields, at) if fields and reference_fields else None
    return between


def analyse(study):
    """One row per finished run, with its errors against the reference."""
    a = study.arguments
    records = []
    for record_file in sorted(study.folder.glob("*/run.json")):
        record = json.loads(record_file.read_text())
        folder = record_file.parent
        if record["kind"] == "fields":
            continue
        if record["exit_status"] != 0:
            record["failed"] = True
            records.append(record)
            continue
        summary = json.loads((folder / "summary.json").read_text())
        record["cost_seconds"] = record.get("cpu_seconds", record["wall_seconds"])
        if record["kind"] == "dem":
            record["series"] = read_dem_series(folder)
            record["wall_seconds_run_case"] = summary["wall_seconds"]
        else:
            start = 0.0
            if record["kind"] == "fit":
                start = summary["comparison"]["continuum_start_rotations"]
            else:
                source = json.loads((pathlib.Path(record["command"][
                    record["command"].index("--from") + 1]) / "summary.json").read_text())
                start = source["comparison"]["continuum_start_rotations"]
            record["series"] = read_continuum_series(folder, start)
            record["continuum_wall_seconds"] = summary["continuum"]["wall_seconds"]
            degree = summary["parameters"]["Continuum"]["Element degree"]
            # Ties (the time steps) go to the smaller time step.
            record["continuum_cells_times_degree"] = (
                summary["continuum"]["cells"] * degree ** 2,
                -summary["parameters"]["Continuum"]["Time step"])
            record["wall_seconds_run_case"] = summary["wall_seconds"]
        records.append(record)
    by_name = {r["name"]: r for r in records}
    reference_name = f"stiffness_1" if "stiffness_1" in by_name else f"seed_{a.seeds[0]}"
    largest = max((r for r in records if r["group"] == "particles" or r["name"] == reference_name),
                  key=lambda r: r["value"] if r["group"] == "particles" else a.particles)
    # The continuum's own discretisation error: against its finest run.
    finest = max((r for r in records if r["kind"] == "continuum" and "series" in r
                  and "three_d" not in r["name"] and r["group"] != "continuum kinematics"),
                 key=lambda r: r["continuum_cells_times_degree"], default=None)
    fields_between = field_errors(study, a.at)
    for record in records:
        if record.get("failed"):
            continue
        reference = largest if record["group"] == "particles" else by_name[reference_name]
        record["reference"] = reference["name"]
        record.update(errors_against(record["series"], reference["series"], a.at))
        record["field_error"] = fields_between(record, reference)
        if finest and record["kind"] == "continuum" and "three_d" not in record["name"]:
            record["continuum_reference"] = finest["name"]
            record["discretisation_error_pp"] = errors_against(record["series"],
                                                               finest["series"],
                                                               a.at)["zone_errors_pp"]["zone_D"]
    # The run-to-run spread: the same errors between every two seeds.
    seeds = [r for r in records if r["group"] == "random seed" and "series" in r]
    spread = [dict(errors_against(x["series"], y["series"], a.at),
                   field_error=fields_between(x, y))
              for i, x in enumerate(seeds) for y in seeds[i + 1:]]
    return records, reference_name, spread


def pareto(points):
    """Indices of the points no other point beats in both time and error."""
    front = []
    for i, (t, e) in enumerate(points):
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for t2, e2 in points):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def spread_of(spread, key="zone_error_pp"):
    """The largest and the median of a measure over the pairs of seeds."""
    values = sorted(pair[key] for pair in spread if pair.get(key) is not None)
    if not values:
        return float("nan"), float("nan")
    return values[-1], values[len(values) // 2]


def table_rows(records, spreads):
    rows = []
    for r in records:
        zones = r.get("zone_errors_pp", {})
        axial = [zones[z] for z in ("zone_A", "zone_B", "zone_C") if z in zones]
        largest, _ = spread_of(spreads[r["alpha"]])
        largest_field, _ = spread_of(spreads[r["alpha"]], "field_error")
        rounded = lambda value, digits=3: round(value, digits) if value is not None else ""
        rows.append({"alpha": r["alpha"], "name": r["name"], "kind": r["kind"],
                     "group": r["group"], "value": r["value"], "exit_status": r["exit_status"],
                     "cores": r["cores"],
                     "cpu_seconds": round(r.get("cpu_seconds", r["wall_seconds"]), 1),
                     "wall_seconds": round(r["wall_seconds"], 1),
                     "reference": r.get("reference", ""),
                     "zone_error_pp": rounded(r.get("zone_error_pp")),
                     "zone_D_error_pp": rounded(zones.get("zone_D")),
                     "axial_zone_error_pp": rounded(max(axial) if axial else None),
                     "radial_index_relative_rms": rounded(r.get("radial_index_relative_rms")),
                     "zone_D_vs_finest_continuum_pp": rounded(r.get("discretisation_error_pp")),
                     "beyond_spread": ("" if "zone_error_pp" not in r or math.isnan(largest)
                                       else r["zone_error_pp"] > largest),
                     "field_rms_error": rounded(r.get("field_error"), 4),
                     "field_beyond_spread": ("" if r.get("field_error") is None or
                                             math.isnan(largest_field)
                                             else r["field_error"] > largest_field)})
    return rows


def cost_model(records, rotations, particles, seeds):
    """CPU time per rotation = a N^p, fitted to the DEM runs of the baseline's
    law at every N (least squares in logs), and the cost of the seed's
    stiffness over the baseline's at the baseline's N: what extrapolates the
    matrix to the seed's 50,000 particles and 20 rotations."""
    baseline = f"seed_{seeds[0]}"
    runs = [r for r in records if "series" in r and
            (r["group"] == "particles" or r["name"] == baseline)]
    if len(runs) < 2:
        return None
    x = [math.log(r["value"] if r["group"] == "particles" else particles) for r in runs]
    y = [math.log(r["cost_seconds"] / rotations) for r in runs]
    mean_x, mean_y = sum(x) / len(x), sum(y) / len(y)
    exponent = (sum((a - mean_x) * (b - mean_y) for a, b in zip(x, y)) /
                sum((a - mean_x) ** 2 for a in x))
    prefactor = math.exp(mean_y - exponent * mean_x)
    by_name = {r["name"]: r for r in records}
    stiffness_factor = (by_name["stiffness_1"]["cost_seconds"] / by_name[baseline]["cost_seconds"]
                        if "stiffness_1" in by_name and "cost_seconds" in by_name["stiffness_1"]
                        else float("nan"))
    return {"exponent": exponent, "seconds_per_rotation_at_1000": prefactor * 1000 ** exponent,
            "seed_stiffness_factor": stiffness_factor,
            "paper_hours_baseline_law": prefactor * 50000 ** exponent * 20 / 3600,
            "paper_hours_seed_law": prefactor * 50000 ** exponent * 20 * stiffness_factor / 3600,
            "runs": len(runs)}


def write_tables(records, spreads, output, models=None):
    """CSV and Markdown of every run, and the seeds' spread per alpha."""
    rows = table_rows(records, spreads)
    with open(output.with_suffix(".csv"), "w", newline="") as table:
        writer = csv.DictWriter(table, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    with open(output.with_suffix(".md"), "w") as table:
        table.write("| alpha | run | group | value | CPU [s] | vs | zone error [pp] | "
                    "zone D [pp] | zones A-C [pp] | radial index rel. rms | beyond spread | "
                    "zone D vs finest continuum [pp] | c_k rms | beyond spread |\n")
        table.write("|" + " --- |" * 14 + "\n")
        for row in rows:
            status = "" if row["exit_status"] == 0 else f" (exit {row['exit_status']})"
            table.write(f"| {row['alpha']} | {row['name']}{status} | {row['group']} | "
                        f"{row['value']} | {row['cpu_seconds']} | {row['reference']} | "
                        f"{row['zone_error_pp']} | {row['zone_D_error_pp']} | "
                        f"{row['axial_zone_error_pp']} | {row['radial_index_relative_rms']} | "
                        f"{'yes' if row['beyond_spread'] is True else ''} | "
                        f"{row['zone_D_vs_finest_continuum_pp']} | {row['field_rms_error']} | "
                        f"{'yes' if row['field_beyond_spread'] is True else ''} |\n")
        table.write("\n| alpha | seed pairs | zone error: largest / median [pp] | "
                    "radial index rel. rms: largest / median | c_k rms: largest / median |\n"
                    "| --- | --- | --- | --- | --- |\n")
        for alpha, spread in spreads.items():
            zone = spread_of(spread)
            index = spread_of(spread, "radial_index_relative_rms")
            field = spread_of(spread, "field_error")
            table.write(f"| {alpha} | {len(spread)} | {zone[0]:.2f} / {zone[1]:.2f} | "
                        f"{index[0]:.2f} / {index[1]:.2f} | {field[0]:.4f} / {field[1]:.4f} |\n")
        table.write("\n| alpha | DEM CPU per rotation ~ N^p: p | at N = 1,000 [s] | "
                    "seed's stiffness / baseline's | 50,000 particles, 20 rotations: baseline "
                    "law / seed's law [core-hours] |\n| --- | --- | --- | --- | --- |\n")
        for alpha, model in (models or {}).items():
            if model:
                table.write(f"| {alpha} | {model['exponent']:.2f} | "
                            f"{model['seconds_per_rotation_at_1000']:.1f} | "
                            f"{model['seed_stiffness_factor']:.1f} | "
                            f"{model['paper_hours_baseline_law']:.1f} / "
                            f"{model['paper_hours_seed_law']:.1f} |\n")
    return rows


# The chart's rows: the measure, its axis label, and the floor that errors
# below it (the references' zeros among them) are drawn at.
CHART_MEASURES = (("zone_error_pp", "largest zone-share error [pp]", 0.2),
                  ("field_error", "concentration fields: largest rms of c_k - c_k(ref) [1]", 0.03))


def draw_panel(axis, records, spread, measure, label, floor):
    """One measure against CPU time for one drum: a marker per run, the
    Pareto front, the run-to-run spread, the references as lines."""
    import matplotlib.pyplot as plt

    markers = {"dem": "o", "fit": "s", "continuum": "^"}
    # The references (error 0 by definition) are lines, not points.
    shown = [r for r in records if r.get(measure) is not None and r["reference"] != r["name"]]
    for r in records:
        if r.get("reference") == r["name"]:
            axis.axvline(r["cost_seconds"], color="0.3", lw=0.8, ls="-.")
            axis.annotate(f"reference {r['name']}", (r["cost_seconds"], 1.5 * floor), rotation=90,
                          fontsize=6, ha="right", va="bottom", color="0.3")
    groups = sorted({r["group"] for r in records})
    colours = {g: plt.cm.tab20(i % 20) for i, g in enumerate(groups)}
    points = [(r["cost_seconds"], max(r[measure], floor)) for r in shown]
    for r, (t, e) in zip(shown, points):
        axis.scatter(t, e, marker=markers[r["kind"]], color=colours[r["group"]],
                     edgecolor="k", linewidth=0.4, s=40, label=r["group"])
        axis.annotate(str(r["value"]), (t, e), fontsize=6, xytext=(3, 2),
                      textcoords="offset points")
    front = pareto(points)
    axis.plot([points[i][0] for i in front], [points[i][1] for i in front], "k--", lw=0.8,
              label="Pareto front")
    largest, median = spread_of(spread, measure)
    if not math.isnan(largest):
        axis.axhspan(floor, largest, color="0.88", zorder=0,
                     label="run-to-run spread (largest over seed pairs)")
        axis.axhline(median, color="0.5", lw=0.6, ls=":", label="its median")
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel("CPU time, one core [s] (continuum: its own, without the DEM it reads)")
    axis.set_ylabel(label)
    handles, labels = axis.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    axis.legend(unique.values(), unique.keys(), fontsize=6, loc="best")


def draw_chart(records_by_alpha, spreads, output):
    """The chart: a column per drum, a row per measure of CHART_MEASURES
    that some run of the study has."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    measures = [m for m in CHART_MEASURES
                if any(r.get(m[0]) is not None for rs in records_by_alpha.values() for r in rs)]
    figure, axes = plt.subplots(len(measures), len(records_by_alpha),
                                figsize=(6.5 * len(records_by_alpha), 5 * len(measures)),
                                squeeze=False)
    for row, (measure, label, floor) in zip(axes, measures):
        for axis, (alpha, records) in zip(row, records_by_alpha.items()):
            draw_panel(axis, records, spreads[alpha], measure, label, floor)
            axis.set_title(f"alpha = {alpha} (o DEM, s fit, ^ continuum)")
    figure.tight_layout()
    figure.savefig(output, dpi=130)


def run_all(studies, jobs):
    """Every study's DEM, the costliest first (the reference of each alpha
    after its baseline, whose fit the continuum runs wait for), then what
    follows each baseline; @p jobs at once, in the order submitted."""
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        pending = []
        for study in studies:
            runs = dem_runs(study)
            future = pool.submit(study.run_dem, *runs[0])
            if not study.arguments.spread_only:
                future.add_done_callback(
                    lambda _, s=study: after_the_baseline(s, pool, pending))
            pending.append(future)
        rest = [dem_runs(study)[1:] for study in studies]
        for i in range(max(len(r) for r in rest)):
            for study, runs in zip(studies, rest):
                if i < len(runs):
                    pending.append(pool.submit(study.run_dem, *runs[i]))
        while pending:
            pending.pop(0).result()


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--alpha", type=int, nargs="+", default=[5, 2])
    parser.add_argument("--cases", type=pathlib.Path, default=pathlib.Path("cases"))
    parser.add_argument("--run-case", type=pathlib.Path,
                        default=pathlib.Path("build/apps/run_case"))
    parser.add_argument("--workdir", type=pathlib.Path, default=pathlib.Path("speed_accuracy"))
    parser.add_argument("--jobs", type=int, default=2, help="runs at once, one core each")
    parser.add_argument("--rotations", type=float, default=2)
    parser.add_argument("--particles", type=int, default=1000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--scales", type=float, nargs="+", default=[0.01, 0.1, 1.0],
                        help="contact stiffness over the seed's")
    parser.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000, 4000])
    parser.add_argument("--widths", type=float, nargs="+", default=[1.0, 0.5, 2.0],
                        help="coarse-graining widths [dbar], the first the baseline's")
    parser.add_argument("--at", type=float, nargs="+", default=[1.0, 2.0],
                        help="rotations at which the zone shares are compared")
    parser.add_argument("--analyse-only", action="store_true")
    parser.add_argument("--spread-only", action="store_true",
                        help="the seeds alone: the run-to-run spread at --particles")
    parser.add_argument("--output", type=pathlib.Path,
                        default=pathlib.Path("speed_accuracy/speed_accuracy"),
                        help="table stem (.csv, .md) and chart (.png)")
    arguments = parser.parse_args()
    arguments.run_case = arguments.run_case.resolve()

    studies = [Study(arguments, alpha) for alpha in arguments.alpha]
    if not arguments.analyse_only:
        run_all(studies, arguments.jobs)

    records_by_alpha, spreads, models = {}, {}, {}
    for study in studies:
        records, reference_name, spread = analyse(study)
        for r in records:
            r["alpha"] = study.alpha
        records_by_alpha[study.alpha] = records
        spreads[study.alpha] = spread
        models[study.alpha] = cost_model(records, arguments.rotations, arguments.particles,
                                         arguments.seeds)
        print(f"alpha {study.alpha}: reference {reference_name}, run-to-run spread "
              f"{spread_of(spread)[0]:.2f} pp", file=sys.stderr)
    arguments.output.parent.mkdir(parents=True, exist_ok=True)
    write_tables([r for rs in records_by_alpha.values() for r in rs], spreads, arguments.output,
                 models)
    draw_chart(records_by_alpha, spreads, arguments.output.with_suffix(".png"))

if __name__ == "__main__":
    main()
