<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile of the biped stack (docs/dds.md). biped walk sets
     FASTRTPS_DEFAULT_PROFILES_FILE to this file; export it yourself when you `ros2 run` the
     nodes. The ROS QoS of each topic still applies (reliability, history, durability):
     this file changes only what ROS QoS does not cover. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- Reliable writers announce what they sent every 20 ms instead of every 3 s (the
         Fast DDS default), so a sample a reader missed (e.g. sent a moment before the
         reader had matched the writer, or dropped by a full buffer) is repaired within
         tens of ms, not after a 2-3 s stall of a lock-step loop. -->
    <data_writer profile_name="biped_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>20000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
