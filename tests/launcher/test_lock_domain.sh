#!/usr/bin/env bash
# formation_launch lock-domain as the shell scripts use it: the domain it
# prints stays locked while the shell holds the pipe, and is free once the
# shell has closed it.
set -euo pipefail
launch=${1:?usage: test_lock_domain.sh FORMATION_LAUNCH}
TMPDIR=$(mktemp -d)
export TMPDIR
trap 'rm -rf "$TMPDIR"' EXIT
exec {fd}< <(exec "$launch" lock-domain --first 7 --last 9)
read -r -u "$fd" domain
[ "$domain" = 7 ] || { echo "FAIL: took domain '$domain', expected 7"; exit 1; }
exec {fd2}< <(exec "$launch" lock-domain --first 7 --last 9)
read -r -u "$fd2" second
[ "$second" = 8 ] || { echo "FAIL: the second lock took '$second', expected 8 (7 is held)"; exit 1; }
if "$launch" lock-domain --first 7 --last 7 >/dev/null 2>&1; then
  echo "FAIL: domain 7 could be taken while held"; exit 1
fi
echo "ok: 7 and 8 held, a third lock of 7 refused"
exec {fd}<&-
for _ in $(seq 1 100); do  # the holder sees the closed pipe and ends
  if exec {fd3}< <(exec "$launch" lock-domain --first 7 --last 7) && read -r -u "$fd3" again; then break; fi
  sleep 0.05
done
[ "${again:-}" = 7 ] || { echo "FAIL: domain 7 not free after its holder's reader closed"; exit 1; }
echo "ok: domain 7 free again once the pipe was closed"
