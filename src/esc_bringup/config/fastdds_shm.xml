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
      <!-- Discovery: FastDDS announces a new participant 5 times at 100 ms and then only every
           3 s; a process that misses the first burst (seen here in 2 of 3 starts) hears of the
           others 3 s late, and a recorder loses the first 3 s of a fast lockstep run. Announce
           for 2 s at start, then every second. -->
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>20</count>
            <period><nanosec>100000000</nanosec></period>
          </initialAnnouncements>
          <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
      <userTransports>
        <transport_id>esc_shm</transport_id>
        <transport_id>esc_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
