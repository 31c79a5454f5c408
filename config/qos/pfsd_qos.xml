<?xml version="1.0" encoding="UTF-8" ?>
<!--
  QoS profiles of pfsd (Fast DDS 2.9). docs/topics.md gives each choice and its reason.
  The V2V participant's profile is chosen by name in config/pfsd.yaml (v2v.participant_profile);
  the others by the names in service/include/pfsd/dds/topics.hpp. Settings that 2.9's XML cannot express
  are applied in code (service/src/dds/dds.cpp): the V2V flow controller (bandwidth limit), data
  sharing off on the V2V writer, and intra-process delivery off for the whole process.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- V2V: UDP only (shared memory does not cross vehicles or containers). Every vehicle of
           a V2V network must use the same maxMessageSize: a participant sizes its receive
           buffer from its own value and truncates larger datagrams of peers. -->
      <transport_descriptor>
        <transport_id>pfsd.v2v_udp</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>1400</maxMessageSize>
        <maxInitialPeersRange>8</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <!-- In-vehicle participant: Fast DDS default transports (UDPv4 + shared memory). -->
    <participant profile_name="pfsd.participant">
      <rtps>
        <name>pfsd</name>
      </rtps>
    </participant>

    <!-- V2V participant: UDP only, 1400-byte datagrams. Discovery keeps Fast DDS's timing
         (announcements every 3 s, 20 s lease): a 10 s period saved ~330 B/s per vehicle but let
         a discovery glitch (an ACKNACK storm, a reader that gets nothing) last until the next
         announcement in about 1 of 7 two-vehicle runs (docs/topics.md). -->
    <participant profile_name="pfsd.v2v_participant">
      <rtps>
        <name>pfsd.v2v</name>
        <userTransports>
          <transport_id>pfsd.v2v_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Sensor inputs. Readers are BEST_EFFORT so they match best-effort and reliable sensor
         writers alike; a late measurement is worth less than the next one. -->
    <data_writer profile_name="pfsd.radar.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.radar.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- Laser scans (sensor_msgs/LaserScan): ROS 2 drivers publish sensor data best effort
         (rclcpp's SensorDataQoS: best effort, keep last 5); the same as the radar. -->
    <data_writer profile_name="pfsd.laser.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.laser.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <data_writer profile_name="pfsd.disparity.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.disparity.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <data_writer profile_name="pfsd.ego_motion.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.ego_motion.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- Global pose (GNSS/INS, 1-100 Hz): like ego-motion, best effort, a lost sample is
         replaced by the next one. -->
    <data_writer profile_name="pfsd.global_pose.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>20</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.global_pose.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>20</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- Full map: reliable + transient local, keep last 1, so a late joiner gets the latest map
         at once. Deadline 200 ms (three radar cycles of 65 ms): a missed deadline is counted. -->
    <data_writer profile_name="pfsd.map.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.map.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- Other vehicles' maps placed in our frame (rt/pfs/v2v/received), keyed by vehicle: like
         the full map, reliable + transient local with the latest per vehicle, so a late joiner
         gets every vehicle's current map. Instances are bounded by v2v.receive.max_vehicles
         (at most 1024; pfsd unregisters a vehicle it stops tracking). -->
    <data_writer profile_name="pfsd.v2v_received.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.v2v_received.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- V2V sample: best effort, volatile, keep last 1 (per vehicle: the topic is keyed), with a
         lifespan of two radar cycles, published asynchronously behind the participant's flow
         controller (added in code, with data sharing off). -->
    <data_writer profile_name="pfsd.v2v.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <lifespan><duration><sec>0</sec><nanosec>130000000</nanosec></duration></lifespan>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <!-- The V2V reader listens on a multicast group (port 0 = the domain's well-known user
         multicast port, 7401 + 250 x domain) and on unicast (0.0.0.0 = every allowed interface,
         port 0 = the participant's user unicast port). A Fast DDS writer sends to the group
         once when two or more readers share it, however many vehicles listen (with unicast
         locators only it sent one copy per reader, and the flow controller, which counts a
         sample once whatever its number of copies, let the link carry several times its limit),
         and to the one reader's unicast locator otherwise. The unicast locator is for peers
         that do not send multicast (Cyclone DDS with AllowMulticast false, a network without
         multicast): with the group alone they could read pfsd's V2V but not send to it, 0 of 50
         samples (docs/topics.md). Its resource limits
         (max_instances = vehicles heard) are set in code from v2v.max_vehicles: Fast DDS's
         default of 10 instances locked the 11th vehicle out. -->
    <data_reader profile_name="pfsd.v2v.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <lifespan><duration><sec>0</sec><nanosec>130000000</nanosec></duration></lifespan>
      </qos>
      <unicastLocatorList>
        <locator><udpv4><address>0.0.0.0</address></udpv4></locator>
      </unicastLocatorList>
      <multicastLocatorList>
        <locator><udpv4><address>239.255.0.1</address></udpv4></locator>
      </multicastLocatorList>
    </data_reader>

    <!-- Status: reliable + transient local, about 1 Hz: a monitor that starts late sees the
         last health report at once. -->
    <data_writer profile_name="pfsd.status.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.status.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- Debug grid: best effort, keep last 1, low rate (a viewer, not a consumer). -->
    <data_writer profile_name="pfsd.grid.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.grid.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- pfsd to its radio process (v2v.radio: separate), in the vehicle: our V2V sample as
         bytes. Reliable, volatile (a radio that restarts sends no old sample), keep last 1. -->
    <data_writer profile_name="pfsd.v2v_outbox.writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.v2v_outbox.reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- pfsd-radio to pfsd (v2v.radio: separate), in the vehicle: the other vehicles' samples the
         radio process decoded and accepted, as bytes, for pfsd to place (rt/pfs/v2v/received).
         Best effort, volatile, the latest per vehicle (keyed), up to 1024 vehicles: pfsd's
         bounded queue and table decide what it keeps. -->
    <data_writer profile_name="pfsd.v2v_inbox.writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="pfsd.v2v_inbox.reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
  </profiles>

  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
