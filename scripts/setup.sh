#!/usr/bin/env bash
# Installs the Debian 12 packages recoat builds and tests with. Idempotent: only what is
# missing is installed, so a machine that has everything makes no network request.
# RECOAT_WITH_PARAVIEW=1 (scripts/test.sh's default) also installs Debian's ParaView (313
# packages, 237 MB; 86 s measured here, up to 3 min on a busy machine), with which the suite
# opens every result sidecar in pvbatch. RECOAT_WITH_FUZZ=1 (also test.sh's default) installs
# clang for the libFuzzer targets. RECOAT_WITH_SLURM=1 (test.sh's default) installs Debian's
# Slurm and munge, with which the suite runs the server's Slurm executor on a one-node cluster.
set -euo pipefail
pkgs=(
  build-essential cmake pkg-config git
  libeigen3-dev            # small fixed-size vector algebra in the engine
  libhdf5-dev              # HDF5 C/C++ API for result files
  libcpp-httplib-dev       # HTTP server and client
  nlohmann-json3-dev       # JSON specs and results
  libgtest-dev libgmock-dev googletest
  libbenchmark-dev
  libsqlite3-dev           # job records of the server
  libssl-dev               # SHA-256 of result files (server, client); httplib's TLS headers
  python3 python3-jsonschema   # test helpers, schema checks
  python3-h5py python3-matplotlib  # result-file checks, recoat plot
)
case "${RECOAT_WITH_FUZZ:-0}" in
  1) pkgs+=(clang libclang-rt-14-dev libomp-14-dev) ;;  # libFuzzer and the sanitizers (scripts/fuzz.sh)
  0) ;;
  *) echo "setup: RECOAT_WITH_FUZZ must be 0 or 1, not '${RECOAT_WITH_FUZZ}'" >&2; exit 2 ;;
esac
case "${RECOAT_WITH_SLURM:-0}" in
  1) pkgs+=(slurm-wlm munge) ;;  # slurmctld, slurmd, sbatch/squeue/scontrol/scancel (tests/server/slurm_cluster.py)
  0) ;;
  *) echo "setup: RECOAT_WITH_SLURM must be 0 or 1, not '${RECOAT_WITH_SLURM}'" >&2; exit 2 ;;
esac
case "${RECOAT_WITH_PARAVIEW:-0}" in
  1) pkgs+=(paraview python3-paraview xvfb) ;;  # pvbatch opens the result files as a user's ParaView would; renders on Xvfb
  0) ;;
  *) echo "setup: RECOAT_WITH_PARAVIEW must be 0 or 1, not '${RECOAT_WITH_PARAVIEW}'" >&2; exit 2 ;;
esac
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
  export DEBIAN_FRONTEND=noninteractive
  echo "setup: installing ${missing[*]}"
  # Try without a package-list refresh first; refresh only if that fails (fresh images ship none).
  $sudo apt-get install -y -q "${missing[@]}" || { $sudo apt-get update -q && $sudo apt-get install -y -q "${missing[@]}"; }
else
  echo "setup: all build dependencies present"
fi
