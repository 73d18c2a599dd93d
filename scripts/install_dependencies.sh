#!/usr/bin/env bash
# Installs every dependency of the project from Debian 12 packages.
# Idempotent: packages already present are left as they are.  Run as root.
set -euo pipefail

packages=(
  build-essential cmake ccache pkg-config
  libdeal.ii-dev          # deal.II 9.4 with PETSc, OpenMPI and the MPI build of HDF5
  libeigen3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev
  numdiff                 # application tests compare outputs with it
  python3-matplotlib      # plots, run as /usr/bin/python3
  python3-h5py            # the plots read the HDF5 fields
  python3-paraview        # a test reads particles.xdmf with ParaView's XDMF reader (python3-vtk9
                          # lacks it, and the two packages conflict)
)

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done

if ((${#missing[@]} == 0)); then
  echo "install_dependencies: all ${#packages[@]} packages present"
  exit 0
fi

echo "install_dependencies: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
