<?xml version="1.0" encoding="UTF-8" ?>
<!-- updraft's DDS QoS, one profile per role; the code names profiles, never QoS values.
     Fast DDS 2.9 format. Point FASTRTPS_DEFAULT_PROFILES_FILE or `- -qos FILE` at a copy
     to change them (e.g. UDP only, or a Discovery Server on a cluster). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- UDPv4 only, on purpose. Fast DDS 2.9.1's shared-memory transport loses a
           participant restarted after a crash: it may reopen the dead one's port while its
           peers keep writing into the deleted segment (eProsima/Fast-DDS#5053, fixed only
           after 2.9), which is exactly what a restarted coordinator or worker does. Measured
           here, the paper sweep ran at 579 runs/s with 1 worker and 781 with 2 over UDP,
           against 612 and 721 over SHM, and UDP leaves nothing in /dev/shm. To use shared
           memory anyway (no crash restarts expected), list updraft_shm first below.
           (Data-sharing, which `updraft run - -data-sharing` uses for the bulk topics, is not
           this transport: its segments are named by each endpoint's GUID, new at every
           start, and updraft run removes those a killed child leaves.) -->
      <transport_descriptor>
        <transport_id>updraft_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>updraft_udp</transport_id>
        <type>UDPv4</type>
        <!-- Room for several 100 kB flight-state batches in flight (the kernel caps these
             at net.core.rmem_max / wmem_max). -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="updraft.participant">
      <rtps>
        <userTransports>
          <transport_id>updraft_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- Announce every second: a participant that joins late (a worker, another
                 team's reader) is matched within about a second, not three. -->
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <leaseDuration><sec>10</sec></leaseDuration>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- The sweep's routed topics (work orders, air batches, run results), each written
         into its receiver's partition by a writer made on first use: TRANSIENT_LOCAL, so
         a sample written before the receiver's reader matched the new writer still
         arrives; KEEP_LAST, so a writer never blocks over UDP (the farm keeps at most 4
         orders in flight per worker, and re-issues an order that got lost). Under
         data-sharing (air batches, and the flight states below) a writer reuses a pool
         sample only once its reader took it, and blocks up to max_blocking_time when all
         depth + 1 are untaken: more than the orders in flight through one receiver. -->
    <data_writer profile_name="updraft.routed">
      <times>
        <!-- Fragments lost on a full UDP socket buffer are repaired on the next heartbeat;
             the default 3 s period stalls a sweep for seconds at a time. -->
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <!-- 16 kept: more than the orders in flight through one receiver (a payload per kept
           sample: a deep history costs megabytes of freshly zeroed buffers). -->
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos></topic>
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

    <!-- Flight-state batches (about 100 kB per run), routed like the others; a shallow
         history, since each sample is large and a worker has at most 4 orders in flight.
         Data-sharing (Fast DDS's default kind, AUTOMATIC) takes this topic and the air
         batches' through shared memory between processes of one host once they bound the
         type (`- -data-sharing-runs`, what `updraft run - -data-sharing` does): the writer's pool then holds
         depth + 1 samples of the bound, as a file in /dev/shm. -->
    <data_writer profile_name="updraft.routed_bulk">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.routed_bulk">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- Presence of every service (updraft/presence). Liveliness is the failure detector:
         each process's work loop asserts it (MANUAL_BY_TOPIC), so a process that dies,
         hangs or is paused is reported not alive once the 1.5 s lease runs out.
         (AUTOMATIC liveliness in Fast DDS 2.9 is lost only when the whole participant's
         lease expires, 10 s here.) -->
    <data_writer profile_name="updraft.presence">
      <times>
        <!-- A presence sample lost among the discovery traffic of many processes starting at
             once is sent again at the next heartbeat: the default 3 s period held up the
             start of a sweep for 3 s (the farm awaits its workers). Heartbeats go out only
             while a sample is unacknowledged. -->
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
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
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>1</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- Latest-value state (sweep progress): a late reader gets the last one. -->
    <data_writer profile_name="updraft.state">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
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
    <!-- Live streams (flight states, detections): reliable, a deep enough history that a
         reader a little behind loses nothing, no durability (old detections are stale). -->
    <data_writer profile_name="updraft.live">
      <times>
        <!-- Samples lost on a busy host are repaired at the next heartbeat: the default 3 s
             period let a detector stopped soon after its last detections take the repair of
             them with it (seen as an `updraft echo` that got 25 of 33 and waited forever). -->
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.live">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- Live flight states, air truth and detections: as updraft.live, but TRANSIENT_LOCAL, so that
         the first samples of a flight, written while a reader is still matching the new
         writer, are not lost (a detector that starts late also fills its window at once).
         A reader that joins late gets up to the last 1000 samples: use time_us to skip
         what is stale. -->
    <data_writer profile_name="updraft.live_states">
      <times>
        <!-- Samples lost on a busy host are repaired at the next heartbeat: the default 3 s
             period let a detector stopped soon after its last detections take the repair of
             them with it (seen as an `updraft echo` that got 25 of 33 and waited forever). -->
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.live_states">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- Detections and thermal estimates: as updraft.live_states, with 5 000 in the history.
         A detector that starts (or renews its participant) works through the flight states'
         history (up to 1 000, from every glider) at once and goes on with the live ones, all
         before a reader has matched its new writer: in an hour under faults 1 048 were
         written before the soak's reader matched one, and the first 48 had left a history of
         1 000. 5 000 holds that burst and 25 s more of that hour's 156 detections a second. -->
    <data_writer profile_name="updraft.detections">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="updraft.detections">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5000</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
