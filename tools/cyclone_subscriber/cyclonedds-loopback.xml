<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS 0.10 configuration for talking to mimic on this host only, over UDP loopback:
    export CYCLONEDDS_URI=file://<path>/cyclonedds-loopback.xml
  The loopback interface has no multicast, so discovery is unicast to the peers listed: Cyclone
  sends its participant announcements to the discovery ports of the first participant indices on
  127.0.0.1, where mimic's Fast DDS participants (the udp participant profile, nodes run with
  transport udp) listen. Across hosts, name the network interface instead and list the other hosts
  as peers (or leave multicast discovery on).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
