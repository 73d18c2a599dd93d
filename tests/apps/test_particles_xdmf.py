#!/usr/bin/python3
"""particles.xdmf as ParaView reads it: a short DEM run, then its XDMF opened
with both of ParaView's XDMF readers (VTK's vtkXdmf3Reader, ParaView's
"Xdmf3 Reader", and vtkXdmfReader, its "Xdmf Reader"), checked against the
snapshots read with h5py.

Usage: test_particles_xdmf.py RUN_CASE CASE_DIR WORK_DIR

Needs /usr/bin/python3 with h5py, numpy and ParaView's VTK (Debian:
python3-paraview; Debian's python3-vtk9 is built without the XDMF readers).
The folder is moved before it is read: the XDMF must refer to the HDF5
files by relative paths.
"""

import glob
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as pipeline
from vtkmodules.vtkIOXdmf2 import vtkXdmfReader
from vtkmodules.vtkIOXdmf3 import vtkXdmf3Reader

N_PARTICLES = 300


def run(run_case, case, work):
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    command = [run_case, case, "--mode", "dem", "--preset", "ci", "--quiet", "--output", "run",
               "--set", f"Sample/Number of particles={N_PARTICLES}",
               "--set", "Drum/Rotations=0.05", "--set", "Output/Interval=0.0005",
               "--set", "Output/Snapshots per rotation=50",
               "--set", "Output/Displacement lags=0"]
    subprocess.run(command, cwd=work, check=True)
    moved = os.path.join(work, "moved")
    os.rename(os.path.join(work, "run"), moved)
    return moved


def snapshots_in_order(folder):
    """(N_r, path) of the snapshots and of particles.h5, by time."""
    paths = glob.glob(os.path.join(folder, "snapshots", "rotation_*.h5"))
    paths.append(os.path.join(folder, "particles.h5"))
    timed = []
    for path in paths:
        with h5py.File(path, "r") as snapshot:
            timed.append((int(snapshot.attrs["step"]), float(snapshot.attrs["rotations"]), path))
    timed.sort()
    # particles.h5 repeats the last snapshot when the end falls on one.
    unique = [entry for k, entry in enumerate(timed) if k == 0 or entry[0] != timed[k - 1][0]]
    return [(rotations, path) for _, rotations, path in unique]


def block(output, name):
    """The block @p name of a time step (the XDMF 3 reader calls the later
    steps' blocks "name[1]", "name[2]", ...)."""
    for k in range(output.GetNumberOfBlocks()):
        if output.GetMetaData(k).Get(output.NAME()).split("[")[0] == name:
            return output.GetBlock(k)
    return None


def check_folder(folder, n_particles, reader_class):
    """The failed checks of @p folder's particles.xdmf, read with VTK's
    @p reader_class."""
    expected = snapshots_in_order(folder)
    failures = []

    def check(condition, message):
        if not condition:
            message = f"{reader_class.__name__}: {message}"
            failures.append(message)
            print("FAIL:", message)

    check(len(expected) >= 3, f"a few snapshots expected, {len(expected)} written")
    reader = reader_class()
    reader.SetFileName(os.path.join(folder, "particles.xdmf"))
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    times = list(info.Get(pipeline.TIME_STEPS()) or [])
    check(np.allclose(times, [rotations for rotations, _ in expected], rtol=0, atol=1e-12),
          f"time steps {times} are not the snapshots' N_r {[r for r, _ in expected]}")

    for rotations, path in expected:
        reader.UpdateTimeStep(rotations)
        output = reader.GetOutputDataObject(0)
        particles = block(output, "particles")
        check(particles is not None, f"N_r = {rotations}: no particles block")
        if particles is None:
            continue
        with h5py.File(path, "r") as snapshot:
            position = snapshot["particles/position"][()]
            n = position.shape[0]
            check(n == n_particles, f"{path}: {n} particles")
            check(particles.GetNumberOfPoints() == n,
                  f"N_r = {rotations}: {particles.GetNumberOfPoints()} points, {n} particles")
            check(particles.GetNumberOfCells() == n,
                  f"N_r = {rotations}: {particles.GetNumberOfCells()} vertices, {n} particles")
            points = np.array([particles.GetPoint(i) for i in range(particles.GetNumberOfPoints())])
            check(points.shape == position.shape and np.array_equal(points, position),
                  f"N_r = {rotations}: the points are not {path}'s positions")
            for name, components, dataset in (
                    ("index", 1, "particles/index"), ("radius", 1, "particles/radius"), ("size_class", 1, "particles/size_class"),
                    ("velocity", 3, "particles/velocity"),
                    ("angular_velocity", 3, "particles/angular_velocity")):
                array = particles.GetPointData().GetArray(name)
                check(array is not None, f"N_r = {rotations}: no point array {name}")
                if array is None:
                    continue
                check(array.GetNumberOfComponents() == components,
                      f"{name}: {array.GetNumberOfComponents()} components, not {components}")
                check(array.GetNumberOfTuples() == n, f"{name}: {array.GetNumberOfTuples()} values")
                values = np.array([array.GetTuple(i) for i in range(array.GetNumberOfTuples())])
                stored = snapshot[dataset][()].reshape(n, components)
                check(np.array_equal(values, stored), f"N_r = {rotations}: {name} differs")

            pairs = snapshot["contacts/particle_pairs"][()]
            contacts = block(output, "contacts")
            if pairs.shape[0] == 0:
                check(contacts is None, f"N_r = {rotations}: a network without pairs")
                continue
            check(contacts is not None, f"N_r = {rotations}: no contacts block")
            if contacts is None:
                continue
            check(contacts.GetNumberOfCells() == pairs.shape[0],
                  f"N_r = {rotations}: {contacts.GetNumberOfCells()} lines, {pairs.shape[0]} pairs")
            last = contacts.GetCell(contacts.GetNumberOfCells() - 1)
            ends = [last.GetPointId(0), last.GetPointId(1)] if last.GetNumberOfPoints() == 2 else []
            check(ends == list(pairs[-1]), f"N_r = {rotations}: last line {ends}, pair {pairs[-1]}")
            force = contacts.GetCellData().GetArray("force")
            check(force is not None and force.GetNumberOfComponents() == 3
                  and np.allclose(force.GetTuple(0), snapshot["contacts/particle_pair_force"][0]),
                  f"N_r = {rotations}: the lines' force array")
    if not failures:
        print(f"particles.xdmf: {len(expected)} time steps read back by {reader_class.__name__}")
    return failures


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    folder = run(*sys.argv[1:])
    failures = [failure for reader_class in (vtkXdmf3Reader, vtkXdmfReader)
                for failure in check_folder(folder, N_PARTICLES, reader_class)]
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")


if __name__ == "__main__":
    main()
