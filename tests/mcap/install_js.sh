#!/usr/bin/env bash
# Installs the independent MCAP reader of the mcap tests (@mcap/core, pinned
# by package-lock.json) into tests/mcap/node_modules with `npm ci`, unless it
# is there already for this lock file. Needs node and npm
# (launch_scripts/install_deps.sh) and the npm registry. Concurrent callers
# are serialised by a lock file.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
command -v node >/dev/null || { echo "install_js: node is missing (launch_scripts/install_deps.sh)" >&2; exit 1; }
command -v npm >/dev/null || { echo "install_js: npm is missing (launch_scripts/install_deps.sh)" >&2; exit 1; }
exec {lock}>"${TMPDIR:-/tmp}/formation_mcap_npm.lock"
flock "$lock"
stamp=$here/node_modules/.formation_lock_sha
want=$(sha256sum "$here/package-lock.json" | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -d "$here/node_modules/@mcap/core" ]; then
  exit 0
fi
echo "install_js: npm ci in $here"
(cd "$here" && npm ci --no-audit --no-fund --loglevel=error)
echo "$want" >"$stamp"
