#!/usr/bin/env bash
# launch_scripts/make_security.sh never waits for input: with an encrypted CA
# key in its directory and a terminal attached (script(1) gives it one,
# where openssl would ask "Enter pass phrase"), it stops with exit 2 and a
# message naming the key, and leaves the key as it was.
set -euo pipefail
src=${SOURCE_DIR:?SOURCE_DIR must point at the source tree}
command -v openssl >/dev/null && command -v script >/dev/null || { echo "SKIP: needs openssl and script"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
make=$src/launch_scripts/make_security.sh
scenario=$src/scenarios/fig2_n3_alpha1.yaml
"$make" "$tmp/sec" --scenario "$scenario" >"$tmp/first.log" 2>&1 || { cat "$tmp/first.log"; fail "first run failed"; }
openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -aes256 -pass pass:secret \
  -out "$tmp/sec/ca/identity_ca.key" 2>/dev/null
cp "$tmp/sec/ca/identity_ca.key" "$tmp/encrypted.key"
rc=0
timeout 60 script -qec "'$make' '$tmp/sec' --scenario '$scenario'" /dev/null </dev/null >"$tmp/out.log" 2>&1 || rc=$?
[ $rc -ne 124 ] || fail "make_security.sh still waiting after 60 s: $(tail -c 300 "$tmp/out.log")"
[ $rc -eq 2 ] || { cat "$tmp/out.log"; fail "exit $rc, expected 2"; }
grep -q "identity_ca.key is encrypted: this script never asks for a passphrase" "$tmp/out.log" ||
  { cat "$tmp/out.log"; fail "no message naming the encrypted key"; }
cmp -s "$tmp/encrypted.key" "$tmp/sec/ca/identity_ca.key" || fail "the encrypted key was replaced"
echo "ok: make_security.sh with an encrypted CA key and a terminal: exit 2, key named and kept"
