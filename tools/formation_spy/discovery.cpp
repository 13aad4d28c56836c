#include "discovery.hpp"

#include <cstdlib>

#include "formation_dds/error.hpp"
#include "formation_io/printable.hpp"

namespace formation::spy {
namespace dds = formation::dds;
namespace {

constexpr std::size_t kBatch = 32;

// Takes loaned built-in samples in batches until none are left.
template <class Sample, class F>
void TakeLoaned(dds_entity_t reader, F&& on_sample) {
  void* samples[kBatch];
  dds_sample_info_t infos[kBatch];
  for (;;) {
    samples[0] = nullptr;
    const dds_return_t n =
        dds::Check(dds_take(reader, samples, infos, kBatch, kBatch), "dds_take (built-in topic)");
    for (dds_return_t i = 0; i < n; ++i)
      on_sample(*static_cast<const Sample*>(samples[i]), infos[i]);
    if (n > 0) dds_return_loan(reader, samples, n);
    if (static_cast<std::size_t>(n) < kBatch) return;
  }
}

dds_entity_t BuiltinReader(const dds::Participant& participant, dds_entity_t topic,
                           const char* what) {
  return static_cast<dds_entity_t>(dds::Check(
      dds_create_reader(participant.Handle(), topic, nullptr, nullptr), "dds_create_reader", what));
}

}  // namespace

Discovery::Discovery(const dds::Participant& participant)
    : participant_reader_(
          BuiltinReader(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, "DCPSParticipant")),
      publication_reader_(
          BuiltinReader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, "DCPSPublication")),
      subscription_reader_(
          BuiltinReader(participant, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, "DCPSSubscription")) {
  dds_guid_t guid;
  dds::Check(dds_get_guid(participant.Handle(), &guid), "dds_get_guid");
  self_key_ = GuidString(guid);
  for (const dds::Entity* r : {&participant_reader_, &publication_reader_, &subscription_reader_}) {
    conditions_.emplace_back(r->Handle(), DDS_ANY_STATE);
  }
}

std::vector<dds_entity_t> Discovery::Conditions() const {
  std::vector<dds_entity_t> out;
  for (const dds::ReadCondition& c : conditions_) out.push_back(c.Handle());
  return out;
}

void Discovery::Poll() {
  TakeLoaned<dds_builtintopic_participant_t>(
      participant_reader_.Handle(),
      [&](const dds_builtintopic_participant_t& p, const dds_sample_info_t& info) {
        const std::string key = GuidString(p.key);
        if (info.instance_state != DDS_IST_ALIVE) {
          participants_.erase(key);
          return;
        }
        if (!info.valid_data) return;
        ParticipantInfo& pi = participants_[key];
        pi.key = key;
        pi.properties.clear();
        uint32_t n = 0;
        char** names = nullptr;
        if (p.qos != nullptr && dds_qget_propnames(p.qos, &n, &names)) {
          for (uint32_t i = 0; i < n; ++i) {
            char* value = nullptr;
            if (dds_qget_prop(p.qos, names[i], &value)) {
              // Names and values are whatever a participant on the domain
              // says: kept printable (escaped), so a stranger's bytes can
              // neither garble the terminal nor break the JSON output.
              pi.properties[io::Printable(names[i])] = io::Printable(value);
              dds_free(value);
            }
            dds_free(names[i]);
          }
          dds_free(names);
        }
        auto prop = [&](const char* name) {
          auto it = pi.properties.find(name);
          return it == pi.properties.end() ? std::string() : it->second;
        };
        pi.host = prop("__Hostname");
        pi.process = prop("__ProcessName");
        const std::string pid = prop("__Pid");
        if (!pid.empty()) pi.pid = std::atoll(pid.c_str());
      });
  auto endpoint = [&](bool writer) {
    return [this, writer](const dds_builtintopic_endpoint_t& e, const dds_sample_info_t& info) {
      const std::string key = GuidString(e.key);
      if (info.instance_state != DDS_IST_ALIVE) {
        endpoints_.erase(key);
        return;
      }
      if (!info.valid_data) return;
      EndpointInfo& ei = endpoints_[key];
      ei.key = key;
      ei.participant_key = GuidString(e.participant_key);
      ei.writer = writer;
      ei.topic = io::Printable(e.topic_name != nullptr ? e.topic_name : "");
      ei.type = io::Printable(e.type_name != nullptr ? e.type_name : "");
      ei.qos = dds::Qos();
      if (e.qos != nullptr) dds::Check(dds_copy_qos(ei.qos.get(), e.qos), "dds_copy_qos");
    };
  };
  TakeLoaned<dds_builtintopic_endpoint_t>(publication_reader_.Handle(), endpoint(true));
  TakeLoaned<dds_builtintopic_endpoint_t>(subscription_reader_.Handle(), endpoint(false));
}

std::vector<const EndpointInfo*> Discovery::TopicEndpoints(const std::string& topic) const {
  std::vector<const EndpointInfo*> out;
  for (const auto& [key, e] : endpoints_) {
    if (e.topic == topic && e.participant_key != self_key_) out.push_back(&e);
  }
  return out;
}

std::string Discovery::Describe(const std::string& participant_key) const {
  auto it = participants_.find(participant_key);
  if (it == participants_.end() || (it->second.process.empty() && !it->second.pid))
    return participant_key;
  const ParticipantInfo& p = it->second;
  std::string s = p.process.empty() ? "?" : p.process;
  if (p.pid) s += "[" + std::to_string(*p.pid) + "]";
  if (!p.host.empty()) s += "@" + p.host;
  return s;
}

}  // namespace formation::spy
