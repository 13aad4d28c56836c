#!/usr/bin/env bash
# Installs the npm packages of the browser test (package.json,
# package-lock.json: puppeteer-core, which downloads no browser; the test
# uses Debian's chromium) into tests/view/node_modules. Idempotent: nothing
# happens when the installed tree is newer than the lock file.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
command -v npm >/dev/null || { echo "install_js: npm missing (launch_scripts/install_deps.sh installs it)" >&2; exit 1; }
if [ -f node_modules/puppeteer-core/package.json ] && [ node_modules/.package-lock.json -nt package-lock.json ]; then
  exit 0
fi
echo "install_js: npm ci in $(pwd)"
PUPPETEER_SKIP_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error
