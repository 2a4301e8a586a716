<?xml version="1.0" encoding="UTF-8" ?>
<!-- updraft's DDS QoS, one profile per role; the code names profiles, never QoS values.
     Fast DDS 2.9 format. Point FASTRTPS_DEFAULT_PROFILES_FILE or `- -qos FILE` at a copy
     to change them (e.g. UDP only, or a Discovery Server on a cluster). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Shared memory between processes of one host; UDP between hosts. -->
      <transport_descriptor>
        <transport_id>updraft_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>updraft_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="updraft.participant">
      <rtps>
        <userTransports>
          <transport_id>updraft_shm</transport_id>
          <transport_id>updraft_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Bulk data that must all arrive: dataset requests, air batches, run results.
         KEEP_ALL; a writer blocks up to 5 s when readers lag rather than failing. -->
    <data_writer profile_name="updraft.bulk">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.bulk">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- Flight-state batches, written into the requesting worker's partition by writers
         made on demand: TRANSIENT_LOCAL so a batch written before the worker's reader
         matched the new writer still arrives. -->
    <data_writer profile_name="updraft.routed">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.routed">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- Work orders: a worker whose reader matches late still gets its orders. -->
    <data_writer profile_name="updraft.orders">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.orders">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- Worker presence. Liveliness is the failure detector: a worker whose process dies
         stops asserting it and its writer is reported not alive after the lease. -->
    <data_writer profile_name="updraft.presence">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>500000000</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>300000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.presence">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- Latest-value state (sweep progress): a late reader gets the last one. -->
    <data_writer profile_name="updraft.state">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.state">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
