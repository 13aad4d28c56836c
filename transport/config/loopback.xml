<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration for runs where every process is on this host.
  Same content as formation::transport::LoopbackConfigXml(101)
  (transport/dds/src/config.cpp): keep the two in sync.

  Use: export CYCLONEDDS_URI=file://$PWD/transport/config/loopback.xml
  (nodes set the built-in equivalent themselves when CYCLONEDDS_URI is unset).
  CYCLONEDDS_URI takes a comma-separated list of files and inline XML, so
  settings can be added on top, e.g.
  CYCLONEDDS_URI="file://.../loopback.xml,<Tracing><Verbosity>config</Verbosity></Tracing>"

  - lo only, no multicast: nothing leaves the machine, discovery is unicast.
  - ParticipantIndex auto, MaxAutoParticipantIndex 100: up to 101 DDS
    processes at once (the default of 9 made the 11th process fail with
    "Failed to find a free participant index"). Indices above 119 would use
    the next domain's ports (7400 + 250 * domain + 10 + 2 * index).
  - Peer 127.0.0.1: unicast discovery; Cyclone probes the port of every
    participant index up to MaxAutoParticipantIndex.
  - EnableTopicDiscoveryEndpoints: inspection tools can find topics and types.
  - Tracing warning to stderr: Cyclone is silent otherwise.
-->
<CycloneDDS>
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
      <EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
