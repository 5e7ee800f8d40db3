#!/usr/bin/env bash
# Installs the Debian 12 packages that the build, the tests and the benchmarks
# need. Idempotent: packages already present are left alone, so a second run
# costs one dpkg query. Run as root (or with sudo available).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libbullet-dev
  libsundials-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  coinor-libipopt-dev
  # testbench identify (docs/identify.md)
  libceres-dev
  python3 python3-matplotlib python3-numpy
  libosmesa6-dev libavcodec-dev libavformat-dev libavutil-dev libswscale-dev
  libfreetype-dev fonts-dejavu-core
  clang-14 libclang-rt-14-dev
  # ctest -L report loads the suite's report.html in headless chromium;
  # xmllint validates its JUnit XML (ctest -L cli).
  chromium libxml2-utils
  # ctest -L slurm starts its own munged, slurmctld and slurmd (tests/slurm/).
  slurmctld slurmd slurm-client munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
