<?xml version="1.0" encoding="UTF-8" ?>
<!-- For `fast-discovery-server -i 0 -l ADDRESS -p 11811 -b -x deploy/dds/discovery_server.xml`:
     the server over UDPv4 only, like updraft's own processes (deploy/dds/profiles.xml).
     With its built-in transports the server also uses shared memory, whose files in
     /dev/shm outlive a server that is killed. Run it BACKUP (-b) from a folder of its own:
     it keeps what it knows there and reloads it when restarted (a plain server restarted
     after SIGKILL does not re-match writers that existed before, eProsima/Fast-DDS#2534). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>server_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="updraft.discovery_server" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>server_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
