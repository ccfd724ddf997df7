<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults for arlight's processes: the graph stays on this host. tools/env.sh points
  FASTRTPS_DEFAULT_PROFILES_FILE here (unless it is already set, or ARLIGHT_NETWORK=hosts picks
  fastdds-hosts.xml) and sets ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, so rmw applies this
  profile as it is: with LOCALHOST, rmw adds a UDP transport of its own that binds every
  interface.
  - Transports: shared memory, and UDP on 127.0.0.1 only. No socket is bound to another
    address, so nothing on the network can reach the graph or list its topics.
  - Discovery: unicast to 127.0.0.1, the ports of participants 0–63 of the domain; no multicast
    (loopback has none).
  - Heartbeat 20 ms (as in fastdds-hosts.xml): a G-buffer (~7 MB) crosses shared memory in
    fragments, and a fragment that finds the segment full is dropped and resent after the
    writer's next heartbeat. Fast DDS's default of 3 s held a frame for seconds on each loss.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>arlight_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>arlight_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>64</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="arlight_loopback" is_default_profile="true">
    <rtps>
      <builtin>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
      </builtin>
      <userTransports>
        <transport_id>arlight_shm</transport_id>
        <transport_id>arlight_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="arlight_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
