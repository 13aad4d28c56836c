#!/usr/bin/env bash
# Installs the Debian packages this project builds, runs and tests with.
# Idempotent: packages already present are left alone; apt-get runs only when
# something is missing. Must run as root (or with sudo available) on Debian 12.
set -euo pipefail

packages=(
  build-essential cmake pkg-config      # compiler and build system
  libeigen3-dev                          # core math
  libyaml-cpp-dev                        # scenario files
  libcli11-dev                           # command lines
  libspdlog-dev libfmt-dev               # logging
  nlohmann-json3-dev                     # metrics / JSON lines
  libgtest-dev                           # unit tests
  cyclonedds-dev cyclonedds-tools        # DDS C API, idlc, ddsperf
  python3 python3-matplotlib python3-numpy python3-yaml  # plots, scenario peeks in scripts
  iproute2 openssl procps                # namespaces, certificates, process tools
  clang libclang-rt-14-dev               # fuzzers: libFuzzer, ASan, UBSan (tests/fuzz)
  libboost-dev                           # formation_spy serve: Boost.Beast HTTP + WebSocket (docs/viewer.md)
  python3-websockets chromium            # live-view tests: independent protocol client, headless browser
)
# npm runs the browser test's driver (tests/view/install_js.sh). A Node.js
# from another source that already brings npm is left alone.
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install_deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install_deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install_deps: done"
