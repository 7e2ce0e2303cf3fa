<?xml version="1.0" encoding="UTF-8"?>
<!-- cadre: Cyclone DDS 0.10 on the loopback interface only (every test and local demo).
     README.md in this folder explains each setting. Nothing leaves `lo`. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Unicast discovery needs fixed port slots; 0.10 defaults to "none" (random ports). -->
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Default 9 allows only 10 participants per domain on the host. -->
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <!-- How long peers keep a silent participant (default 10 s); SPDP every 0.8 x this. -->
      <LeaseDuration>1s</LeaseDuration>
    </Discovery>
    <Internal>
      <!-- A writer created at a takeover: its first samples reach late-matched readers within a
           heartbeat/NACK round (defaults 100 ms each). README.md: "Failover". -->
      <HeartbeatInterval>20ms</HeartbeatInterval>
      <NackDelay>10ms</NackDelay>
    </Internal>
  </Domain>
</CycloneDDS>
