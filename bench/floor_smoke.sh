#!/usr/bin/env bash
# ctest bench.dds_floor_exchanges: formation_dds_floor with each exchange
# (direct, star, relay; waitsets and listeners) for 3 robots and 50 steps on
# a private domain. Each run must finish (exit 0, "ok": true): in the relay
# every robot checks that each tick carries every peer's output of the
# previous step, so a relay that drops or stales a peer's state fails here.
# A smoke test of the benchmark, no figures (about 2-4 s).
set -euo pipefail
floor=${1:?usage: floor_smoke.sh FORMATION_DDS_FLOOR}
exec {lockfd}< <(exec "$(dirname "$floor")/../launcher/formation_launch" lock-domain --first 1 --last 230)
read -r -u "$lockfd" domain || { echo "floor_smoke: no free DDS domain" >&2; exit 1; }
for exchange in direct star relay; do
  for mode in --waitsets --listeners; do
    line=$(timeout 60 "$floor" --robots 3 --steps 50 --warmup 5 --domain "$domain" --exchange "$exchange" "$mode") ||
      { echo "FAIL: --exchange $exchange $mode exited $?: $line" >&2; exit 1; }
    case $line in
      *"\"exchange\": \"$exchange\""*"\"ok\": true"*) echo "ok: $line" ;;
      *) echo "FAIL: --exchange $exchange $mode: $line" >&2; exit 1 ;;
    esac
  done
done
