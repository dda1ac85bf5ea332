<?xml version="1.0" encoding="UTF-8" ?>
<!-- Faster SPDP announcements (cuts rare 3 s discovery stalls); discovery stays on loopback
     because every run also sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.  Writers send a
     heartbeat every 0.1 s, not Fast DDS's 3 s: a reliable reader acknowledges a sample on the
     next heartbeat, so a node's final zero (wait_for_all_acked) is confirmed in 0.1 s, not
     1.9-2.7 s (measured 2026-12-21). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="fast_discovery" is_default_profile="true">
    <rtps><builtin><discovery_config>
      <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
      <leaseDuration><sec>5</sec></leaseDuration>
      <initialAnnouncements><count>10</count><period><nanosec>50000000</nanosec></period></initialAnnouncements>
    </discovery_config></builtin></rtps>
  </participant>
  <data_writer profile_name="quick_heartbeat" is_default_profile="true">
    <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
  </data_writer>
</profiles>
