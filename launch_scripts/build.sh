#!/usr/bin/env bash
# Installs what is missing (launch_scripts/install_deps.sh), then configures
# and builds the project into build/ (Release unless BUILD_TYPE says otherwise).
# Usage: launch_scripts/build.sh [extra cmake -D options]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/launch_scripts/install_deps.sh"
build_dir=${BUILD_DIR:-$root/build}
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "$@" >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
