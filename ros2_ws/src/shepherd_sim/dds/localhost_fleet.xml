<?xml version="1.0" encoding="UTF-8"?>
<!-- shepherd's default Fast DDS profile: discovery on this host for fleets of 100+ participants.
     Used with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT (scripts/env.sh and the launcher set both):
     with LOCALHOST, rmw_fastrtps replaces these transports with its own UDPv4 transport whose
     maxInitialPeersRange is 32, so every participant announces itself only to the discovery ports of
     participant indices 0..31 of the domain, and a participant with index >= 32 is found only by
     those 32 (the "32 herders" limit; two at index >= 32 never find each other).
     Here: UDPv4 only (no shared memory files), whitelisted to 127.0.0.1, unicast, initial peer
     127.0.0.1 with maxInitialPeersRange 120 = every participant index whose ports lie in this
     domain's 250-port block ((250 - 10) / 2); mutation_tries 119 so that up to 120 participants per
     host and domain bind a discovery port (Fast DDS's default 100 lets the 102nd fail silently);
     4 MB receive buffers (the full-mesh announcements of 100 participants overflow the 212 kB default).
     Domain ids: 0..101 (above, the 120 indices reach the ephemeral port range or beyond 65535).
     Measurements: results/reliability.md ("Fleet" section). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>shepherd_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>120</maxInitialPeersRange>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="shepherd_localhost_fleet" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
          <mutation_tries>119</mutation_tries>
        </builtin>
        <userTransports>
          <transport_id>shepherd_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
