#!/usr/bin/env bash
# Installs the Debian 12 packages xcsf-arm needs, and nothing when all of them are present.
# Idempotent: safe to run before every build. Needs root (or sudo) only when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libtbb-dev libhdf5-dev hdf5-tools nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  clang-format clang libclang-rt-14-dev
  python3-numpy python3-h5py python3-matplotlib python3-jsonschema
)
# For the Slurm integration test (tests/slurm, scripts/slurm_local.sh) only: when they cannot be
# installed, setup goes on and that test is skipped with a message.
OPTIONAL_PACKAGES=(munge slurmctld slurmd slurm-client)

installed() {
  dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"
}

missing=()
for p in "${PACKAGES[@]}"; do
  installed "$p" || missing+=("$p")
done
optional=()
for p in "${OPTIONAL_PACKAGES[@]}"; do
  installed "$p" || optional+=("$p")
done

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
# The optional packages are tried only where installing needs no password (root, or sudo -n), and
# their failure never fails the setup.
can_install() {
  [ -z "$SUDO" ] || sudo -n true 2>/dev/null
}
if [ "${#optional[@]}" -gt 0 ] && ! can_install; then
  echo "setup: note: ${optional[*]} missing (the Slurm integration test will be skipped)"
  optional=()
fi

if [ "${#missing[@]}" -eq 0 ] && [ "${#optional[@]}" -eq 0 ]; then
  echo "setup: the ${#PACKAGES[@]} required packages are present"
  exit 0
fi

export DEBIAN_FRONTEND=noninteractive
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
if [ "${#optional[@]}" -gt 0 ]; then
  echo "setup: installing ${optional[*]} (for the Slurm integration test)"
  # Their maintainer scripts try to start the daemons; without an init system that fails
  # harmlessly (the test starts its own, scripts/slurm_local.sh).
  if ! { [ "${#missing[@]}" -gt 0 ] || $SUDO apt-get update -qq; } ||
    ! $SUDO apt-get install -y -qq --no-install-recommends "${optional[@]}"; then
    echo "setup: warning: could not install ${optional[*]}; the Slurm integration test will be skipped"
  fi
fi
