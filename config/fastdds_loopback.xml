<?xml version="1.0" encoding="UTF-8" ?>
<!-- Faster SPDP announcements (cuts rare 3 s discovery stalls); discovery stays on loopback
     because every run also sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="fast_discovery" is_default_profile="true">
    <rtps><builtin><discovery_config>
      <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
      <leaseDuration><sec>5</sec></leaseDuration>
      <initialAnnouncements><count>10</count><period><nanosec>50000000</nanosec></period></initialAnnouncements>
    </discovery_config></builtin></rtps>
  </participant>
</profiles>
