#!/usr/bin/env bash
# Installs what is missing (Debian 12, as root), then configures and builds ArmorFlow (Release).
# Idempotent: on a machine where everything is installed it only builds.
#   ARMORFLOW_BUILD_DIR  build folder (default: <repo>/build)
#   ARMORFLOW_WERROR=1   treat warnings as errors (CI)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ARMORFLOW_BUILD_DIR:-$ROOT/build}

PACKAGES=(
  cmake g++ make pkg-config git
  libeigen3-dev libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler libhdf5-dev
  libyaml-cpp-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev libnlopt-cxx-dev libboost-dev
  python3 python3-h5py python3-numpy python3-matplotlib python3-zmq python3-protobuf
  iproute2 procps
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "== installing: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then echo "setup.sh: installing packages needs root (run as root or with sudo)" >&2; exit 1; fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

echo "== configuring $BUILD"
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release \
  -DARMORFLOW_WERROR="$([ "${ARMORFLOW_WERROR:-0}" = 1 ] && echo ON || echo OFF)" > "$BUILD.configure.log" 2>&1 \
  || { cat "$BUILD.configure.log" >&2; exit 1; }
echo "== building ($(nproc) jobs)"
cmake --build "$BUILD" -j"$(nproc)"
