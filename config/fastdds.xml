<?xml version="1.0" encoding="UTF-8"?>
<!-- The Fast DDS profile of the stack's processes (docs/ros.md, "Transport"): the built-in
     transports (shared memory, UDPv4), the shared-memory one with a deeper port. A port
     holds the descriptors of the messages waiting for one process's listening thread;
     Fast DDS's default of 512 is about 60 ms of the control path's messages, and a stall
     of that thread longer than that (this project's 2-core VMs stall for 3-11 ms every few
     seconds, 100 ms at times) dropped best-effort samples before they reached the
     recorder: 4096 descriptors hold about half a second. The health check of a port stays
     Fast DDS's 1 s, set here so nobody shortens it: a listener that does not answer within
     it is taken for dead and what its port holds is dropped, and a stalled process is not a
     dead one (a recorder stopped for 0.5 s lost 1538 messages with a check of 100 ms, none
     with 1 s: test_recording.py). biped walk sets FASTRTPS_DEFAULT_PROFILES_FILE to this
     file unless a profile is set already; `ros2 run` users export it. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>biped_shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
        <port_queue_capacity>4096</port_queue_capacity>
        <healthy_check_timeout_ms>1000</healthy_check_timeout_ms>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>biped_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="biped_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>biped_shm</transport_id>
          <transport_id>biped_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
