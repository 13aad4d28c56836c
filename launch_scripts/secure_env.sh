#!/usr/bin/env bash
# Per-node DDS Security configuration (docs/security.md). Source it, then
# start each process with its own identity:
#
#   . launch_scripts/secure_env.sh
#   CYCLONEDDS_URI=$(formation_secure_uri OUTDIR robot_1) build/robot_node/robot_node SCEN --id 1 ...
#
# formation_secure_uri OUTDIR NODE [BASE] prints a CYCLONEDDS_URI value:
# BASE (default: the loopback configuration,
# file://.../transport/config/loopback.xml; e.g. a multi-host configuration
# instead) followed by the Domain/Security element of
# transport/config/secure.xml.in filled in with the absolute paths of
# Debian's security plugins and of NODE's certificate, key and permissions in
# OUTDIR (made by launch_scripts/make_security.sh). It fails (non-zero,
# message on stderr) when something is missing.
# formation_secure_plugin_dir prints the plugins' folder
# ($FORMATION_SECURITY_PLUGIN_DIR, else from dpkg -L libddsc0debian).
# Running it as a script prints the URI: secure_env.sh OUTDIR NODE.

_formation_secure_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

formation_secure_plugin_dir() {
  local dir="${FORMATION_SECURITY_PLUGIN_DIR:-}" lib
  if [ -z "$dir" ]; then
    lib=$(dpkg -L libddsc0debian 2>/dev/null | grep '/libdds_security_auth\.so$' | head -n 1)
    [ -n "$lib" ] || lib=$(ls /usr/lib/*/libddsc0debian/libdds_security_auth.so /usr/local/lib/libdds_security_auth.so \
                             /usr/lib/libdds_security_auth.so 2>/dev/null | head -n 1)
    [ -n "$lib" ] && dir=$(dirname "$lib")
  fi
  local so
  for so in libdds_security_auth.so libdds_security_ac.so libdds_security_crypto.so; do
    if [ -z "$dir" ] || [ ! -f "$dir/$so" ]; then
      echo "formation_secure_plugin_dir: no $so (Debian: apt-get install libddsc0debian; or set FORMATION_SECURITY_PLUGIN_DIR)" >&2
      return 1
    fi
  done
  printf '%s\n' "$dir"
}

formation_secure_uri() {
  if [ $# -lt 2 ] || [ $# -gt 3 ]; then
    echo "usage: formation_secure_uri OUTDIR NODE_NAME [BASE_URI]" >&2
    return 2
  fi
  local dir node=$2 base=${3:-} plugins loopback template f xml
  dir=$(cd "$1" 2>/dev/null && pwd) || { echo "formation_secure_uri: no directory $1 (make it with launch_scripts/make_security.sh)" >&2; return 1; }
  plugins=$(formation_secure_plugin_dir) || return 1
  loopback="$_formation_secure_root/transport/config/loopback.xml"
  template="$_formation_secure_root/transport/config/secure.xml.in"
  for f in "$loopback" "$template" "$dir/ca/identity_ca.pem" "$dir/ca/permissions_ca.pem" "$dir/governance.p7s" \
           "$dir/nodes/$node/cert.pem" "$dir/nodes/$node/key.pem" "$dir/nodes/$node/permissions.p7s"; do
    if [ ! -r "$f" ]; then
      echo "formation_secure_uri: missing $f (launch_scripts/make_security.sh $1 --nodes $node)" >&2
      return 1
    fi
  done
  case "$dir$plugins$loopback" in
    *,*) echo "formation_secure_uri: paths must not contain a comma: $dir $plugins" >&2; return 1 ;;
  esac
  xml=$(sed -e '/<?xml/d' -e '/<!--/,/-->/d' \
            -e "s|@PLUGIN_DIR@|$plugins|g" \
            -e "s|@IDENTITY_CA@|$dir/ca/identity_ca.pem|g" \
            -e "s|@PERMISSIONS_CA@|$dir/ca/permissions_ca.pem|g" \
            -e "s|@GOVERNANCE@|$dir/governance.p7s|g" \
            -e "s|@CERTIFICATE@|$dir/nodes/$node/cert.pem|g" \
            -e "s|@PRIVATE_KEY@|$dir/nodes/$node/key.pem|g" \
            -e "s|@PERMISSIONS@|$dir/nodes/$node/permissions.p7s|g" "$template" |
        tr '\n' ' ' | sed -e 's/>[[:space:]]*</></g' -e 's/^[[:space:]]*//' -e 's/[[:space:]]*$//')
  case "$xml" in
    *@*@*|*,*) echo "formation_secure_uri: $template left a placeholder or a comma: $xml" >&2; return 1 ;;
  esac
  printf '%s,%s\n' "${base:-file://$loopback}" "$xml"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  set -euo pipefail
  formation_secure_uri "$@"
fi
