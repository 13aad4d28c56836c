<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration that launch_scripts/run_scenario.sh gives each
  process it starts with discovery hub (relay runs) or across network
  namespaces (docs/dds.md, "Start-up of large teams"), one process at a time
  through the variables below. Unset, every variable gives the loopback
  configuration of transport/config/loopback.xml.

    FORMATION_DDS_INTERFACE  the interface (default lo)
    FORMATION_DDS_INDEX      the participant index: a number (the process's
                             own ports, 7400 + 250 * domain + 10 + 2 * index,
                             +1 for data) or auto (the first free one)
    FORMATION_DDS_MAX_INDEX  the highest index probed at each address without
                             a port (default 100)
    FORMATION_DDS_PEERS      where this process announces itself: addresses
                             (every index probed) and address:port entries
                             (that port only), comma-separated
    FORMATION_DDS_TOPICS     whether it announces its topics (default true)

  - The world and the planner probe every index of every host; a relaying
    robot announces itself only to the world's and the planner's discovery
    ports, so robots never discover each other: the discovery of a run is
    N + 2 participant exchanges instead of (N + 2)^2.
  - Robots announce no topics with discovery hub: the world and the planner
    announce the same ones (what formation_spy needs to find their types).
  - SocketReceiveBufferSize max 8 MiB (Cyclone asks for 1 MiB by default;
    the kernel caps the request at net.core.rmem_max and doubles it): at 96
    robots the world's discovery socket, which every robot talks to at once,
    dropped datagrams with the default.
-->
<CycloneDDS>
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${FORMATION_DDS_INTERFACE:-lo}"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>${FORMATION_DDS_INDEX:-auto}</ParticipantIndex>
      <MaxAutoParticipantIndex>${FORMATION_DDS_MAX_INDEX:-100}</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="${FORMATION_DDS_PEERS:-127.0.0.1}"/>
      </Peers>
      <EnableTopicDiscoveryEndpoints>${FORMATION_DDS_TOPICS:-true}</EnableTopicDiscoveryEndpoints>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default" max="8MiB"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
