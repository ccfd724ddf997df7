<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults for a graph split over hosts (ARLIGHT_NETWORK=hosts before sourcing
  tools/env.sh; docs/graph.md, "Across hosts"): transports and discovery as Fast DDS,
  FASTDDS_BUILTIN_TRANSPORTS, ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_STATIC_PEERS make them. Only
  the writers' heartbeat is set, to 20 ms for the reason fastdds.xml gives.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="arlight_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
