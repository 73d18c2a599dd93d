#!/usr/bin/env python3
"""bench/snapshot_to_data.py: the stored run's particles.h5 as a LAMMPS data
file gives every position, velocity, spin and diameter back to the last bit
(read here from the text), and run_case takes it as its Sample/Start state.

usage: test_snapshot_to_data.py RUN_CASE SOURCE_DIR WORK_DIR
"""

import os
import shutil
import subprocess
import sys

import h5py
import numpy

run_case, source, work = (os.path.abspath(a) for a in sys.argv[1:4])
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
stored = os.path.join(source, "tests", "data", "dem_alpha5_n1000_seed1")
data = os.path.join(work, "start.data")
subprocess.run([sys.executable, os.path.join(source, "bench", "snapshot_to_data.py"),
                os.path.join(stored, "particles.h5"), data], check=True)

with h5py.File(os.path.join(stored, "particles.h5"), "r") as file:
    p = file["particles"]
    # Snapshots of older runs, as this one, have no index: particle order.
    index = p["index"][...] if "index" in p else numpy.arange(len(p["radius"]))
    expected = {int(i) + 1: (int(k) + 1, 2 * r, x, v, w) for i, k, r, x, v, w in
                zip(index, p["size_class"][...], p["radius"][...], p["position"][...],
                    p["velocity"][...], p["angular_velocity"][...])}

atoms, velocities, section = {}, {}, None
for line in open(data):
    words = line.split()
    if words in (["Atoms", "#", "granular"], ["Velocities"]):
        section = words[0]
    elif section == "Atoms" and len(words) == 7:
        atoms[int(words[0])] = (int(words[1]), float(words[2]), numpy.array(words[4:7], float))
    elif section == "Velocities" and len(words) == 7:
        velocities[int(words[0])] = numpy.array(words[1:7], float)
failures = []
if sorted(atoms) != sorted(expected) or sorted(velocities) != sorted(expected):
    failures.append(f"ids: {len(atoms)} atoms, {len(velocities)} velocities, "
                    f"{len(expected)} particles")
for atom_id, (type_, diameter, x, v, w) in expected.items():
    if atom_id not in atoms or atom_id not in velocities:
        continue
    read_type, read_diameter, read_x = atoms[atom_id]
    if read_type != type_ or read_diameter != diameter or not numpy.array_equal(read_x, x) \
            or not numpy.array_equal(velocities[atom_id], numpy.concatenate([v, w])):
        failures.append(f"atom {atom_id} differs from the snapshot")
        break

# The stored run's own case takes it as its start state (its drum, law and sample).
result = subprocess.run([run_case, os.path.join(source, "cases", "drum_alpha5"), "--validate",
                         "--mode", "dem", "--preset", "ci",
                         "--set", "Sample/Number of particles=1000",
                         "--set", f"Sample/Start state={data}"],
                        cwd=work, capture_output=True, text=True)
if result.returncode != 0:
    failures.append(f"run_case --validate exit {result.returncode}: {result.stderr}")

for failure in failures:
    print("FAIL:", failure)
print("ok" if not failures else f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
