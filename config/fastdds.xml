<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults for arlight's processes (tools/env.sh points FASTRTPS_DEFAULT_PROFILES_FILE
  here unless it is already set). A G-buffer is ~7 MB: Fast DDS sends it in fragments through a
  512 KB shared-memory segment, and a fragment that finds the segment full is dropped and
  resent only after the writer's next heartbeat. Fast DDS's default heartbeat period is 3 s, so
  each loss held a frame for up to 3 s (the graph ran at 0.2× the one-process FPS); with 20 ms a
  loss costs a tenth of a frame. Transports are left as Fast DDS (or FASTDDS_BUILTIN_TRANSPORTS)
  chooses them. Measured: docs/results.md, "The graph".
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="arlight_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
