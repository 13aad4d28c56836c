#!/usr/bin/env bash
# Runs a scenario as a multi-process system: one world_node, one
# planner_node and one robot_node per robot, talking over Cyclone DDS on a
# private domain over loopback. Builds nothing (see launch_scripts/build.sh).
# The launcher program formation_launch does the work (docs/launcher.md):
# it reads the scenario, takes a free DDS domain, starts, watches and stops
# the processes, and names a crash with its signal and backtrace.
#
# Usage: launch_scripts/run_scenario.sh SCENARIO [options]
#   --out DIR           run directory (default runs/<scenario file stem>)
#   --force             replace an existing run directory (without: exit 2)
#   --realtime          pace by the wall clock (default: lockstep, deterministic)
#   --pace X            lockstep, but sim time never runs ahead of X times the
#                       wall clock (1: real time)
#   --exchange M        direct or relay, over the scenario's network.exchange
#   --domain N          DDS domain id (default: the first free one from 1 up)
#   --lease S           liveliness lease [s] (default 1)
#   --startup-timeout S how long processes wait for each other (default 30)
#   --timeout S         the longest the run may take [s]; then it is stopped, exit 124
#   --view [PORT]       live view on PORT (default 8765; docs/viewer.md)
#   --no-plots          skip the plots
#   --log-level L       trace, debug, info, warn, error (default info)
#   --discovery D       mesh, hub or auto (docs/dds.md, "Start-up of large teams")
#   --netns LIST        spread the run over these network namespaces (needs root)
#   --only LIST         start only these processes here, e.g. world,planner,robot_1
#   --secure DIR        DDS Security identities from DIR (docs/security.md)
#   -h, --help          the full text (formation_launch run --help)
# Exit codes: the world's (0: complete run), 1 (run not complete), 2 (bad
# option or scenario, nothing started), 124 (--timeout), 130 (Ctrl-C).
# Environment: BUILD_DIR (default build/), CYCLONEDDS_URI (docs/launcher.md).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$root/build}
launch=$build_dir/launcher/formation_launch
if [ ! -x "$launch" ]; then
  echo "run_scenario: missing $launch: build first (launch_scripts/build.sh)" >&2
  exit 2
fi
# exec: the launcher's pid is this script's, so a signal to it reaches the launcher.
exec "$launch" run --build-dir "$build_dir" --source-dir "$root" "$@"
