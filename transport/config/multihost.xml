<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration for a run whose processes are on several hosts
  (docs/inspection.md, "Across hosts"). Unicast only: every host lists the
  addresses of all hosts of the run, itself included, and nothing is sent by
  multicast (which many networks, VPNs and clouds drop).

  Set on every host, before starting any process of the run:

    export FORMATION_DDS_INTERFACE=eth0            # this host's interface to the others
    export FORMATION_DDS_PEERS=10.0.0.1,10.0.0.2   # every host of the run (IP or DNS name)
    export CYCLONEDDS_URI=file://$PWD/transport/config/multihost.xml

  Optional: FORMATION_DDS_MAX_INDEX (default 31), the highest participant
  index, i.e. DDS processes per host (robots + world/planner + tools) minus
  one. Every host must use the same value.

  Cyclone expands ${VAR} (and ${VAR:-default}, ${VAR:?message}) in element
  text and attribute values of configuration files. Peer Address takes a
  comma-separated list. CYCLONEDDS_URI takes a comma-separated list of files
  and inline XML fragments, so settings can be added on top, e.g.
  CYCLONEDDS_URI="file://.../multihost.xml,<Tracing><Verbosity>config</Verbosity></Tracing>"
  (prints the configuration as parsed, with every variable expanded).

  - NetworkInterface by name: the interface that reaches the other hosts.
    Addresses of other interfaces are not advertised, so peers never try an
    unreachable one. A name that does not exist fails at start-up ("does
    not match an available interface").
  - AllowMulticast false: discovery and data are unicast to the peers.
  - ParticipantIndex auto / MaxAutoParticipantIndex: each process takes a
    free index, i.e. a fixed pair of ports (7400 + 250 * domain + 10 + 2 *
    index, +1 for data); unicast discovery probes the ports of every index up
    to the maximum on every peer. With the default 31: up to 32 processes per
    host. Firewalls must pass UDP ports 7400 + 250 * domain up to
    7400 + 250 * domain + 11 + 2 * MaxAutoParticipantIndex between the hosts.
  - Peers: every host of the run (the local one too: processes on the same
    host find each other through it).
  - EnableTopicDiscoveryEndpoints: formation_spy list and other inspection
    tools can see topics and their types.
  - Tracing warning to stderr: Cyclone is silent otherwise (a missing peer,
    an interface that is down, a participant-index shortage).
  The lockstep/lease settings are the nodes' own (run_scenario.sh passes the
  same --lease and --domain to every process, on every host).
-->
<CycloneDDS>
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${FORMATION_DDS_INTERFACE:?set FORMATION_DDS_INTERFACE to the network interface that reaches the other hosts (see transport/config/multihost.xml)}"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>${FORMATION_DDS_MAX_INDEX:-31}</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="${FORMATION_DDS_PEERS:?set FORMATION_DDS_PEERS to the comma-separated addresses of every host of the run (see transport/config/multihost.xml)}"/>
      </Peers>
      <EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
