#!/usr/bin/env bash
# Large teams over DDS: the relay nodes against the DDS floor of the same
# exchange, side by side in one run, per team size N (docs/benchmarks.md,
# "Large teams"):
#   floor star   formation_dds_floor --exchange star --discovery hub: the tick
#                out, each robot's output back, robots discover only the world
#                (the bound of any exchange through the world);
#   floor relay  the same with the relayed states in the tick (bench/floor.idl);
#   relay nodes  run_scenario.sh --exchange relay (discovery hub) on N robots
#                on a circle (formation_sim_bench --write-scenario), through
#                bench/node_bench.py: steady steps/s from the world's clock,
#                start-up (launch to the first step), VmHWM of each robot
#                process from /proc, trajectory.csv against formation_sim;
#   direct       for N <= DIRECT_MAX (default 32): the nodes with the direct
#                exchange (discovery mesh) and the direct floor, for comparison.
# Every line records the load average when it ran (the machine is shared).
# Each size runs REPEAT times (default 3), the kinds interleaved within each
# repeat; the table gives the median of each kind and, for the ratio, the
# range of the per-repeat ratios (a repeat's nodes over the same repeat's
# floor), so a noisy machine shows as a wide range.
# Usage: bench/scale_bench.sh [SIZES (default "2:20000 4:10000 8:5000
#        16:3000 32:1500 64:800 96:400", N:STEPS)]; FLOOR_TIMEOUT (default 60 s);
#        DIRECT_MAX (default 32); REPEAT (default 3). Results:
#        $RESULTS/scale.jsonl (default RESULTS=/tmp/formation_bench_results),
#        and the table on stdout.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build}
results=${RESULTS:-/tmp/formation_bench_results}
floor=$build/bench/formation_dds_floor
for b in "$floor" "$build/bench/formation_sim_bench" "$build/world_node/world_node"; do
  [ -x "$b" ] || { echo "scale_bench: missing $b (build with -DFORMATION_BUILD_BENCH=ON)" >&2; exit 2; }
done
mkdir -p "$results"
sizes=${1:-2:20000 4:10000 8:5000 16:3000 32:1500 64:800 96:400}
repeat=${REPEAT:-3}
timeout=${FLOOR_TIMEOUT:-60}
direct_max=${DIRECT_MAX:-32}
exec {lockfd}< <(exec "$build/launcher/formation_launch" lock-domain --first 99 --last 40)
read -r -u "$lockfd" domain || { echo "scale_bench: no free DDS domain" >&2; exit 2; }
load() { cut -d' ' -f1-3 /proc/loadavg; }
out=$results/scale.jsonl
: >"$out"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/formation_scale_bench.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
emit() { echo "${1%\}}, \"kind\": \"$2\", \"load\": \"$3\", \"rep\": $rep}" | tee -a "$out"; }
run_floor() {  # run_floor N STEPS EXCHANGE DISCOVERY
  local l line
  l=$(load)
  line=$("$floor" --robots "$1" --steps "$2" --warmup $(($2 / 10 + 10)) --runs 1 --domain "$domain" \
    --exchange "$3" --discovery "$4" --listeners --timeout "$timeout") || true
  [ -n "$line" ] || line="{\"robots\": $1, \"steps\": $2, \"exchange\": \"$3\", \"ok\": false}"
  emit "$line" "floor_$3" "$l"
}
run_nodes() {  # run_nodes N STEPS EXCHANGE
  local l line
  l=$(load)
  rm -f "$tmp/nodes.jsonl"
  # run_scenario.sh takes its own domain (the first free one).
  /usr/bin/python3 "$root/bench/node_bench.py" --build-dir "$build" --robots "$1" \
    --seconds "$(awk -v s="$2" 'BEGIN { print s / 100 }')" --exchange "$3" --startup-timeout 60 \
    --out "$tmp/nodes.jsonl" >/dev/null 2>&1 || true
  line=$(tail -n 1 "$tmp/nodes.jsonl" 2>/dev/null || true)
  [ -n "$line" ] || line="{\"robots\": $1, \"steps\": $2, \"ok\": false}"
  emit "$line" "nodes_$3" "$l"
}
date_start=$(date -u +%Y-%m-%dT%H:%M:%SZ) load_start=$(load)
for spec in $sizes; do
  n=${spec%%:*} steps=${spec##*:}
  for rep in $(seq 1 "$repeat"); do
    run_floor "$n" "$steps" star hub
    run_nodes "$n" "$steps" relay
    run_floor "$n" "$steps" relay hub
    if [ "$n" -le "$direct_max" ]; then
      run_nodes "$n" "$steps" direct
      run_floor "$n" "$steps" direct mesh
    fi
  done
done >&2
commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)
git -C "$root" diff --quiet 2>/dev/null || commit+="+changes"
/usr/bin/python3 - "$out" "$date_start" "$load_start" "$(load)" "$commit" "$repeat" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
by = {}  # robots -> kind -> rows, in repeat order
for r in rows:
    by.setdefault(r.get("robots"), {}).setdefault(r["kind"], []).append(r)
def fmt(x, d=0):
    return "n/a" if x is None else f"{x:,.{d}f}"
def ok(rs):
    return [r for r in rs or [] if r.get("ok")]
def median(rs, key):
    v = [r[key] for r in ok(rs) if r.get(key) is not None]
    return statistics.median(v) if v else None
print(f"Measured {sys.argv[2]} at commit {sys.argv[5]}, {sys.argv[6]} repeats per size (medians; the ratio's "
      f"range over the repeats in brackets); load average at the start {sys.argv[3]}, at the end {sys.argv[4]}.\n")
print("| N | floor star steps/s | relay nodes steps/s | relay nodes / star floor | floor relay steps/s | "
      "real-time factor (relay nodes) | start-up relay nodes / star floor [s] | VmHWM per robot, median / max [MB] | "
      "trajectory = formation_sim | direct nodes / floor steps/s | direct start-up nodes / floor [s] | load (1 min) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for n in sorted(k for k in by if k):
    k = by[n]
    star, relay, frelay = k.get("floor_star"), k.get("nodes_relay"), k.get("floor_relay")
    dn, df = k.get("nodes_direct"), k.get("floor_direct")
    rs, rr = median(star, "steps_per_s"), median(relay, "steps_per_s")
    pairs = [b["steps_per_s"] / a["steps_per_s"] for a, b in zip(star or [], relay or [])
             if a.get("ok") and b.get("ok")]
    ratio = f"{rr / rs:.2f} [{min(pairs):.2f}-{max(pairs):.2f}]" if rs and rr and pairs else "n/a"
    st = lambda rs_: fmt(median(rs_, "startup_s"), 1) if ok(rs_) else "failed"
    good = ok(relay)
    mem = (f"{statistics.median(r['vmhwm_kb_robot_median'] for r in good) / 1024:.1f} / "
           f"{max(r['vmhwm_kb_robot_max'] for r in good) / 1024:.1f}" if good else "n/a")
    same = ("yes" if all(r.get("identical_to_formation_sim") for r in good) else "NO") if good else "n/a"
    if len(good) < len(relay or []):
        same += f" ({len(relay) - len(good)} of {len(relay)} runs failed)"
    direct = f"{fmt(median(dn, 'steps_per_s'))} / {fmt(median(df, 'steps_per_s'))}" if dn or df else ""
    dstart = f"{st(dn)} / {st(df)}" if dn or df else ""
    loads = sorted(float(r["load"].split()[0]) for rs_ in k.values() for r in rs_)
    print(f"| {n} | {fmt(rs)} | {fmt(rr)} | {ratio} | {fmt(median(frelay, 'steps_per_s'))} | "
          f"{fmt(rr / 100 if rr else None, 2)} | {st(relay)} / {st(star)} | {mem} | {same} | {direct} | {dstart} | "
          f"{loads[0]:g}-{loads[-1]:g} |")
PY
