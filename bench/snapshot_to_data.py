#!/usr/bin/env python3
"""A particle snapshot of run_case (particles.h5, snapshots/*.h5) as a LAMMPS
data file (atom_style granular, with its Velocities section), which
Sample/Start state, LIGGGHTS' read_data and dem_drum_scene read.

usage: bench/snapshot_to_data.py SNAPSHOT.h5 OUTPUT.data [--density 3500]
Atom type k + 1 is size class k; ids follow the snapshot's particle index
plus one. Exit status: 0 done, 2 bad input.
"""

import argparse
import os
import sys

import h5py
import numpy


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("snapshot")
    parser.add_argument("output")
    parser.add_argument("--density", type=float, default=3500.0, help="[kg/m^3]")
    args = parser.parse_args()
    try:
        with h5py.File(args.snapshot, "r") as file:
            particles = file["particles"]
            x = particles["position"][...].reshape(-1, 3)
            v = particles["velocity"][...].reshape(-1, 3)
            w = particles["angular_velocity"][...].reshape(-1, 3)
            r = particles["radius"][...].ravel()
            k = particles["size_class"][...].ravel()
            index = particles["index"][...].ravel() if "index" in particles else numpy.arange(len(r))
    except (OSError, KeyError) as error:
        print(f"snapshot_to_data: {args.snapshot} is not a particle snapshot of run_case: {error}",
              file=sys.stderr)
        sys.exit(2)
    order = numpy.argsort(index)
    low, high = x.min(axis=0) - 2 * r.max(), x.max(axis=0) + 2 * r.max()
    temporary = args.output + ".tmp"
    with open(temporary, "w") as out:
        out.write(f"LAMMPS data file from {os.path.basename(args.snapshot)} of run_case\n\n"
                  f"{len(r)} atoms\n{int(k.max()) + 1} atom types\n\n")
        for axis, name in enumerate("xyz"):
            out.write(f"{low[axis]!r} {high[axis]!r} {name}lo {name}hi\n")
        out.write("\nAtoms # granular\n\n")
        for i in order:
            out.write(f"{index[i] + 1} {k[i] + 1} {2 * r[i]!r} {args.density!r} "
                      f"{x[i, 0]!r} {x[i, 1]!r} {x[i, 2]!r}\n")
        out.write("\nVelocities\n\n")
        for i in order:
            out.write(f"{index[i] + 1} {v[i, 0]!r} {v[i, 1]!r} {v[i, 2]!r} "
                      f"{w[i, 0]!r} {w[i, 1]!r} {w[i, 2]!r}\n")
    os.replace(temporary, args.output)


if __name__ == "__main__":
    main()
