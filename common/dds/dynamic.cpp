#include "dds/dynamic.h"

#include "dds/pubsub.h"

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastrtps/types/DynamicDataFactory.h>
#include <fastrtps/types/DynamicType.h>
#include <fastrtps/types/DynamicTypeMember.h>
#include <fastrtps/types/MemberDescriptor.h>
#include <fastrtps/types/TypeDescriptor.h>
#include <fastrtps/types/TypeObjectFactory.h>
#include <fmt/format.h>

#include <map>

namespace updraft::dds {

using namespace eprosima::fastrtps::types;
using json = nlohmann::ordered_json;

DynamicType_ptr dynamic_type(const std::string& name) {
  auto* factory = TypeObjectFactory::get_instance();
  const TypeIdentifier* id = factory->get_type_identifier(name, true);
  const TypeObject* object = factory->get_type_object(name, true);
  if (!id || !object) throw std::runtime_error(fmt::format("no type object registered for {}", name));
  DynamicType_ptr type = factory->build_dynamic_type(name, id, object);
  if (!type) throw std::runtime_error(fmt::format("cannot build the dynamic type of {}", name));
  return type;
}

namespace {

json complex_to_json(DynamicData* data, const DynamicType_ptr& type);

/// Member (or element) `id` of `data`, whose type is `type`.
json value_to_json(DynamicData* data, MemberId id, const DynamicType_ptr& type) {
  switch (type->get_kind()) {
    case TK_BOOLEAN: return data->get_bool_value(id);
    case TK_BYTE: return data->get_byte_value(id);
    case TK_INT16: return data->get_int16_value(id);
    case TK_UINT16: return data->get_uint16_value(id);
    case TK_INT32: return data->get_int32_value(id);
    case TK_UINT32: return data->get_uint32_value(id);
    case TK_INT64: return data->get_int64_value(id);
    case TK_UINT64: return data->get_uint64_value(id);
    case TK_FLOAT32: return data->get_float32_value(id);
    case TK_FLOAT64: return data->get_float64_value(id);
    case TK_CHAR8: return std::string(1, data->get_char8_value(id));
    case TK_STRING8: return data->get_string_value(id);
    case TK_ENUM: return data->get_enum_value(id);
    case TK_ALIAS: return value_to_json(data, id, type->get_descriptor()->get_base_type());
    case TK_STRUCTURE:
    case TK_SEQUENCE:
    case TK_ARRAY: {
      DynamicData* inner = data->loan_value(id);
      if (!inner) return nullptr;
      json out = complex_to_json(inner, type);
      data->return_loaned_value(inner);
      return out;
    }
    default: return fmt::format("<type kind {}>", static_cast<int>(type->get_kind()));
  }
}

json complex_to_json(DynamicData* data, const DynamicType_ptr& type) {
  if (type->get_kind() == TK_STRUCTURE) {
    std::map<MemberId, DynamicTypeMember*> members;  // ordered by id: declaration order
    type->get_all_members(members);
    json out = json::object();
    for (const auto& [id, member] : members) {
      out[member->get_name()] = value_to_json(data, id, member->get_descriptor()->get_type());
    }
    return out;
  }
  // Sequences and arrays: elements by index.
  const DynamicType_ptr element = type->get_descriptor()->get_element_type();
  json out = json::array();
  const std::uint32_t n = data->get_item_count();
  for (std::uint32_t i = 0; i < n; ++i) out.push_back(value_to_json(data, i, element));
  return out;
}

}  // namespace

json to_json(DynamicData* data, const DynamicType_ptr& type) { return complex_to_json(data, type); }

DynamicReader::DynamicReader(Participant& participant, const std::string& topic_name, const std::string& idl_type_name,
                             const std::string& registered_type_name, const char* profile,
                             const std::vector<std::string>& partitions, OnSample on_sample)
    : participant_(participant), type_(dynamic_type(idl_type_name)), on_sample_(std::move(on_sample)) {
  using namespace eprosima::fastdds::dds;
  // The sample to take into exists before the reader: its listener may run at once (a
  // TRANSIENT_LOCAL writer's history arrives as soon as it matches).
  sample_ = DynamicDataFactory::get_instance()->create_data(type_);
  // As every typed reader's: a payload it cannot read is refused, not thrown into Fast DDS.
  auto* pubsub = new GeneratedType<DynamicPubSubType>(type_);
  pubsub->setName((registered_type_name.empty() ? idl_type_name : registered_type_name).c_str());
  auto* topic = participant.topic(topic_name, pubsub);
  SubscriberQos sqos = SUBSCRIBER_QOS_DEFAULT;
  for (const auto& p : partitions) sqos.partition().push_back(p.c_str());
  subscriber_ = participant.get()->create_subscriber(sqos);
  if (!subscriber_) throw std::runtime_error(fmt::format("cannot create a subscriber for {}", topic_name));
  reader_ = subscriber_->create_datareader_with_profile(topic, profile, this,
                                                        StatusMask::data_available() << StatusMask::subscription_matched());
  if (!reader_) {
    participant.get()->delete_subscriber(subscriber_);
    DynamicDataFactory::get_instance()->delete_data(sample_);
    throw std::runtime_error(fmt::format("cannot create a reader for {} with QoS profile '{}'", topic_name, profile));
  }
}

DynamicReader::~DynamicReader() {
  reader_->set_listener(nullptr);
  check_deleted(subscriber_->delete_datareader(reader_), "reader", "a dynamically typed topic");
  check_deleted(participant_.get()->delete_subscriber(subscriber_), "subscriber", "a dynamically typed topic");
  DynamicDataFactory::get_instance()->delete_data(sample_);
}

void DynamicReader::on_data_available(eprosima::fastdds::dds::DataReader* reader) {
  eprosima::fastdds::dds::SampleInfo info;
  while (reader->take_next_sample(sample_, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data && on_sample_) {
      const auto ns = [](const eprosima::fastrtps::rtps::Time_t& t) {
        return static_cast<std::uint64_t>(t.seconds()) * 1000000000ull + t.nanosec();
      };
      on_sample_(to_json(sample_, type_), writer_id(info), info.sample_identity.sequence_number().to64long(),
                 {ns(info.source_timestamp), ns(info.reception_timestamp)});
    }
  }
}

}  // namespace updraft::dds
