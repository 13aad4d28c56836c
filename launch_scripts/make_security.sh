#!/usr/bin/env bash
# Makes the DDS Security material of a run (docs/security.md): a throw-away
# identity CA and permissions CA, a certificate and key per node, the
# domain's governance document and one permissions document per node, both
# signed by the permissions CA (openssl smime -sign -text). Idempotent: what
# exists and is still valid is kept (the CAs, the node keys and
# certificates, the signed documents whose content did not change); what is
# missing, invalid or different is (re)made.
#
# Usage: launch_scripts/make_security.sh OUTDIR [options]
#   --nodes LIST        comma-separated node names, e.g. world,planner,robot_1
#   --scenario FILE     the nodes of a scenario: world, planner, robot_<id> per robot
#                       (--nodes and --scenario add up; default: world,planner)
#   --domain N          the DDS domain the documents allow (default: 0-230, the
#                       domains run_scenario.sh and the tests pick from)
#   --days D            validity of new certificates and permissions (default 30)
#   --protection KIND   ENCRYPT (default) or SIGN: RTPS, discovery, liveliness
#                       and metadata protection (topic data is always encrypted)
#   --quiet             print only errors
#   -h, --help          this text
#
# Roles, from the node name (each node is granted exactly its own topics):
#   world            publishes world_tick, obstacles, ready; subscribes robot_output,
#                    robot_failure, ready
#   planner          publishes mission, ready; subscribes obstacles, ready
#   robot_<N>        publishes robot_output, robot_failure, ready; subscribes world_tick,
#                    robot_output, obstacles, mission, ready
#   observer*, tool* (inspection tools) publish ready; subscribe all five topics
# (topics are formation/<name>; see README.md, "Topics").
#
# OUTDIR layout (private keys are mode 600, OUTDIR 700):
#   ca/identity_ca.{pem,key}  ca/permissions_ca.{pem,key}
#   governance.xml governance.p7s
#   nodes/<node>/{cert.pem,key.pem,permissions.xml,permissions.p7s}
# Use: launch_scripts/secure_env.sh (formation_secure_uri OUTDIR NODE).
set -euo pipefail
umask 077

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; }
die() { echo "make_security: $*" >&2; exit 2; }
log() { [ "${quiet:-0}" -eq 1 ] || echo "make_security: $*"; }

out="" nodes_arg="" scenario="" domain="" days=30 protection=ENCRYPT quiet=0
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --nodes) nodes_arg=${2:?--nodes needs a list}; shift 2 ;;
    --scenario) scenario=${2:?--scenario needs a file}; shift 2 ;;
    --domain) domain=${2:?--domain needs a number}; shift 2 ;;
    --days) days=${2:?--days needs a number}; shift 2 ;;
    --protection) protection=${2:?--protection needs ENCRYPT or SIGN}; shift 2 ;;
    --quiet) quiet=1; shift ;;  # only errors
    -*) die "unknown option $1 (see --help)" ;;
    *) [ -z "$out" ] || die "one OUTDIR only (got '$out' and '$1')"; out=$1; shift ;;
  esac
done
[ -n "$out" ] || { usage >&2; exit 2; }
command -v openssl >/dev/null || die "openssl not found (Debian: apt-get install openssl)"
[[ "$days" =~ ^[1-9][0-9]*$ ]] || die "--days must be a positive integer (got '$days')"
[[ "$protection" =~ ^(ENCRYPT|SIGN)$ ]] || die "--protection must be ENCRYPT or SIGN (got '$protection')"
if [ -n "$domain" ]; then
  [[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || die "--domain must be 0..232 (got '$domain')"
  domains_xml="<id>$domain</id>"
else
  domains_xml="<id_range><min>0</min><max>230</max></id_range>"
fi

# ---- the node list -----------------------------------------------------------
nodes=()
if [ -n "$scenario" ]; then
  [ -f "$scenario" ] || die "no such scenario file: $scenario"
  mapfile -t ids < <(/usr/bin/python3 - "$scenario" <<'PY'
import sys
try:
    import yaml
    doc = yaml.safe_load(open(sys.argv[1])) or {}
    for i, r in enumerate(doc.get("robots") or []):
        print(r.get("id", i + 1))
except Exception as e:
    print(f"make_security: cannot read robots from {sys.argv[1]}: {e}", file=sys.stderr)
    sys.exit(1)
PY
  ) || die "cannot read the robots of $scenario"
  [ ${#ids[@]} -gt 0 ] || die "no robots in $scenario"
  nodes+=(world planner)
  for id in "${ids[@]}"; do nodes+=("robot_$id"); done
fi
if [ -n "$nodes_arg" ]; then
  IFS=, read -r -a more <<<"$nodes_arg"
  nodes+=("${more[@]}")
fi
[ ${#nodes[@]} -gt 0 ] || nodes=(world planner)
mapfile -t nodes < <(printf '%s\n' "${nodes[@]}" | awk 'NF && !seen[$0]++')

role_of() {
  case "$1" in
    world) echo world ;;
    planner) echo planner ;;
    robot_[0-9]*) [[ "$1" =~ ^robot_[0-9]+$ ]] && echo robot || echo "" ;;
    observer*|tool*) echo observer ;;
    *) echo "" ;;
  esac
}
for n in "${nodes[@]}"; do
  [[ "$n" =~ ^[A-Za-z0-9_]{1,64}$ ]] || die "bad node name '$n' (letters, digits, _; at most 64)"
  [ -n "$(role_of "$n")" ] || die "unknown role for node '$n' (world, planner, robot_<N>, observer*, tool*)"
done

# Topics each role publishes / subscribes (the node sources: world_node/world.cpp,
# planner_node/planner_node.cpp, robot_node/robot.cpp, and the Barrier every node runs).
publishes() {
  case "$1" in
    world) echo "world_tick obstacles ready" ;;
    planner) echo "mission ready" ;;
    robot) echo "robot_output robot_failure ready" ;;
    observer) echo "ready run_control" ;;  # run_control: the live view's pause/step/pace
  esac
}
subscribes() {
  case "$1" in
    world) echo "robot_output robot_failure ready run_control" ;;
    planner) echo "obstacles ready" ;;
    robot|observer) echo "world_tick robot_output obstacles mission ready" ;;
  esac
}

# ---- helpers -------------------------------------------------------------------
mkdir -p "$out" || die "cannot create $out"
out=$(cd "$out" && pwd)
[ -w "$out" ] || die "$out is not writable"
chmod 700 "$out"
mkdir -p "$out/ca" "$out/nodes"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# No openssl call may wait for input: keys are read with an empty passphrase
# (-passin pass:, so an encrypted key fails instead of prompting on the
# terminal) and with stdin from /dev/null.
ossl() {  # openssl with its errors shown only on failure
  if ! openssl "$@" </dev/null >"$tmp/ossl.out" 2>"$tmp/ossl.err"; then
    echo "make_security: openssl $1 failed:" >&2
    sed 's/^/  /' "$tmp/ossl.err" >&2
    exit 1
  fi
}
iso_date() { date -u -d "$1" +%Y-%m-%dT%H:%M:%SZ; }  # openssl's "Dec 13 19:00:00 2025 GMT"
valid_cert() {  # valid_cert CERT CA: signed by CA and valid for at least one more day
  [ -f "$1" ] && openssl verify -CAfile "$2" "$1" >/dev/null 2>&1 &&
    openssl x509 -in "$1" -noout -checkend 86400 >/dev/null 2>&1
}
cert_facts() {  # cert_facts CERT: sets subject (RFC 2253), not_before, not_after (ISO 8601, UTC)
  local facts
  facts=$(openssl x509 -in "$1" -noout -subject -startdate -enddate -nameopt RFC2253) || die "cannot read $1"
  subject=$(sed -n 's/^subject=//p' <<<"$facts")
  not_before=$(iso_date "$(sed -n 's/^notBefore=//p' <<<"$facts")")
  not_after=$(iso_date "$(sed -n 's/^notAfter=//p' <<<"$facts")")
}

make_ca() {  # make_ca NAME "COMMON NAME"
  local key="$out/ca/$1.key" pem="$out/ca/$1.pem"
  # An encrypted CA key is neither used (that would mean a prompt) nor replaced.
  if [ -f "$key" ] && ! openssl pkey -in "$key" -passin pass: -noout </dev/null >/dev/null 2>&1 &&
     grep -q "ENCRYPTED" "$key"; then
    die "$key is encrypted: this script never asks for a passphrase (decrypt it with openssl pkey, or remove $out/ca for a new CA)"
  fi
  if [ -f "$key" ] && [ -f "$pem" ] && openssl x509 -in "$pem" -noout -checkend 86400 >/dev/null 2>&1 &&
     [ "$(openssl pkey -in "$key" -passin pass: -pubout 2>/dev/null)" = "$(openssl x509 -in "$pem" -noout -pubkey 2>/dev/null)" ]; then
    return 1  # kept
  fi
  ossl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$key"
  ossl req -x509 -new -key "$key" -sha256 -days "$days" -subj "/O=formation_control/CN=$2" -out "$pem"
  chmod 600 "$key"
  chmod 644 "$pem"
  return 0
}

sign() {  # sign XML P7S: (re)sign XML with the permissions CA unless P7S already holds exactly it
  if [ -f "$2" ] && openssl smime -verify -text -in "$2" -CAfile "$out/ca/permissions_ca.pem" \
       -out "$tmp/signed.txt" >/dev/null 2>&1 && tr -d '\r' <"$tmp/signed.txt" | cmp -s - "$1"; then
    return 1  # kept
  fi
  ossl smime -sign -text -in "$1" -out "$2" -signer "$out/ca/permissions_ca.pem" -inkey "$out/ca/permissions_ca.key" -passin pass:
  chmod 644 "$2"
  return 0
}

install_if_changed() {  # install_if_changed NEW DEST: true if DEST changed
  if [ -f "$2" ] && cmp -s "$1" "$2"; then return 1; fi
  cp "$1" "$2"
  chmod 644 "$2"
  return 0
}

# ---- the CAs ---------------------------------------------------------------------
made_ca=0
if make_ca identity_ca "formation identity CA"; then log "new identity CA"; made_ca=1; fi
if make_ca permissions_ca "formation permissions CA"; then log "new permissions CA"; fi

# ---- governance: the whole domain ------------------------------------------------
cat >"$tmp/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Governance of the formation_control DDS domain (made by launch_scripts/make_security.sh).
     Only authenticated participants that the permissions CA allowed on the domain may join;
     every formation/* topic is access-controlled for reading and writing, its data encrypted,
     its discovery and liveliness protected. Any other topic has no rule and cannot be created. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$domains_xml</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$protection</discovery_protection_kind>
      <liveliness_protection_kind>$protection</liveliness_protection_kind>
      <rtps_protection_kind>$protection</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>formation/*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$protection</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
install_if_changed "$tmp/governance.xml" "$out/governance.xml" && log "governance.xml written" || true
sign "$out/governance.xml" "$out/governance.p7s" && log "governance.p7s signed" || true

# ---- one identity and one permissions document per node --------------------------
topics_xml() {  # topics_xml NAMES...
  local t
  for t in "$@"; do printf '            <topic>formation/%s</topic>\n' "$t"; done
}
for n in "${nodes[@]}"; do
  d="$out/nodes/$n"
  mkdir -p "$d"
  role=$(role_of "$n")
  if [ $made_ca -eq 1 ] || [ ! -f "$d/key.pem" ] || ! valid_cert "$d/cert.pem" "$out/ca/identity_ca.pem"; then
    ossl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$d/key.pem"
    ossl req -new -key "$d/key.pem" -subj "/O=formation_control/CN=$n" -out "$tmp/$n.csr"
    ossl x509 -req -in "$tmp/$n.csr" -CA "$out/ca/identity_ca.pem" -CAkey "$out/ca/identity_ca.key" -passin pass: \
      -set_serial "0x$(openssl rand -hex 8)" -sha256 -days "$days" -out "$d/cert.pem"
    chmod 600 "$d/key.pem"
    chmod 644 "$d/cert.pem"
    log "$n: new key and certificate ($role)"
  fi
  cert_facts "$d/cert.pem"
  # shellcheck disable=SC2046
  cat >"$tmp/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of node $n (role $role), made by launch_scripts/make_security.sh:
     exactly the topics it publishes and subscribes to, nothing else. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="formation_$n">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>$domains_xml</domains>
        <publish>
          <topics>
$(topics_xml $(publishes "$role"))
          </topics>
        </publish>
        <subscribe>
          <topics>
$(topics_xml $(subscribes "$role"))
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  install_if_changed "$tmp/permissions.xml" "$d/permissions.xml" && log "$n: permissions.xml written" || true
  sign "$d/permissions.xml" "$d/permissions.p7s" && log "$n: permissions.p7s signed" || true
done

log "ready: ${#nodes[@]} nodes (${nodes[*]}) in $out"
