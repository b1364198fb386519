<?xml version="1.0" encoding="UTF-8" ?>
<!--
  FastDDS profile of esc-ros, selected with FASTRTPS_DEFAULT_PROFILES_FILE (scripts/env.sh and
  the launcher set it). The builtin shared-memory segment is 512 KB, so a 640x480 rgb8 image
  (900 KB) falls back to fragmented UDP with retransmit spikes; this profile gives every
  participant one 16 MB shared-memory transport for same-host traffic, and keeps UDPv4 so that
  other hosts and tools without the profile still discover and hear the graph.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>esc_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
      <maxMessageSize>16777216</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>esc_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="esc_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>esc_shm</transport_id>
        <transport_id>esc_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
