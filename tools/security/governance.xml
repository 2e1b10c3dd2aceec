<?xml version="1.0" encoding="UTF-8"?>
<!--
  mimic's DDS Security governance (OMG DDS Security 1.1, section 9.4.1.2), for domains 0-230 (the
  nodes accept 0-232, but Cyclone DDS 0.10 rejects a governance or permissions document naming a
  domain above 230, its largest). tools/security/make_certs.sh signs it with the set's CA (openssl smime) into
  governance.p7s; the nodes load the signed copy.

  * No unauthenticated participant joins (PKI-DH with a certificate of the set's CA), and joining
    needs a permissions document signed by the same CA (join access control).
  * Every RTPS message is encrypted and authenticated (AES-GCM), discovery and liveliness too.
  * Every topic: reading and writing are access-controlled (each node's permissions say which
    topics it may publish and subscribe), and each sample's payload and submessages are encrypted.
-->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>230</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
