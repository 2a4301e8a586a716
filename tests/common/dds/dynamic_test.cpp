// Printing from the type description: a sample of a type that no updraft code knows
// (tests/data/echo_probe.idl, type objects generated at build time) becomes JSON with every
// field, in declaration order, nested structs, sequences and arrays included.
#include "dds/dynamic.h"
#include "dds/pubsub.h"

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastrtps/types/DynamicDataFactory.h>
#include <gtest/gtest.h>

#include "echo_probe.h"
#include "echo_probePubSubTypes.h"

void registerecho_probeTypes();  // echo_probeTypeObject.h, declared (its header is not Eigen-safe)

TEST(DynamicJson, EveryFieldOfAnUnknownTypeShowsInOrder) {
  registerecho_probeTypes();
  probe::Everything s;
  s.name("glider 7");
  s.flag(2);
  s.ok(true);
  s.count(4000000000U);
  s.offset_us(-12);
  s.speed_m_s(9.25);
  s.first_part().label("in");
  s.first_part().value_m_s(-0.5);
  s.samples_m_s({1.5, -2.25});
  probe::Part a, b;
  a.label("a");
  a.value_m_s(1.0);
  b.label("b");
  b.value_m_s(2.0);
  s.parts({a, b});
  s.corners_m({0.125, 0.25, 0.5});
  // Serialised as on the wire, read back through the dynamic type.
  probe::EverythingPubSubType pubsub;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(pubsub.getSerializedSizeProvider(&s)());
  ASSERT_TRUE(pubsub.serialize(&s, &payload));
  const auto type = updraft::dds::dynamic_type("probe::Everything");
  eprosima::fastrtps::types::DynamicPubSubType dynamic(type);
  auto* data = eprosima::fastrtps::types::DynamicDataFactory::get_instance()->create_data(type);
  ASSERT_TRUE(dynamic.deserialize(&payload, data));
  const auto json = updraft::dds::to_json(data, type);
  eprosima::fastrtps::types::DynamicDataFactory::get_instance()->delete_data(data);
  EXPECT_EQ(json.dump(),
            "{\"name\":\"glider 7\",\"flag\":2,\"ok\":true,\"count\":4000000000,\"offset_us\":-12,\"speed_m_s\":9.25,"
            "\"first_part\":{\"label\":\"in\",\"value_m_s\":-0.5},\"samples_m_s\":[1.5,-2.25],"
            "\"parts\":[{\"label\":\"a\",\"value_m_s\":1.0},{\"label\":\"b\",\"value_m_s\":2.0}],"
            "\"corners_m\":[0.125,0.25,0.5]}");
}

TEST(DynamicJson, AnUnregisteredTypeIsAClearError) {
  EXPECT_THROW(
      {
        try {
          updraft::dds::dynamic_type("no::SuchType");
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "no type object registered for no::SuchType");
          throw;
        }
      },
      std::runtime_error);
}

TEST(DynamicJson, APayloadTheDynamicTypeCannotReadIsRefusedNotThrown) {
  // GIVEN a sample whose encapsulation says XCDR2 (0x0007), on which Fast CDR 1 throws
  registerecho_probeTypes();
  probe::Everything s;
  s.name("xcdr2");
  probe::EverythingPubSubType pubsub;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(pubsub.getSerializedSizeProvider(&s)());
  ASSERT_TRUE(pubsub.serialize(&s, &payload));
  payload.data[1] = 0x07;
  // WHEN `updraft echo`'s dynamic type (dds::DynamicReader registers this one) reads it
  const auto type = updraft::dds::dynamic_type("probe::Everything");
  updraft::dds::GeneratedType<eprosima::fastrtps::types::DynamicPubSubType> dynamic(type);
  auto* data = eprosima::fastrtps::types::DynamicDataFactory::get_instance()->create_data(type);
  // THEN it is refused, not thrown into Fast DDS's listener thread (which terminates)
  bool read = true;
  EXPECT_NO_THROW(read = dynamic.deserialize(&payload, data));
  EXPECT_FALSE(read);
  eprosima::fastrtps::types::DynamicDataFactory::get_instance()->delete_data(data);
}
