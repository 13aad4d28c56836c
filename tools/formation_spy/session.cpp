#include <stdexcept>

#include "commands.hpp"
#include "project_topics.hpp"

namespace formation::spy {
namespace {

int Configured(const DdsOptions& options) {
  ConfigureDds(options);
  return options.domain;
}

}  // namespace

Session::Session(const DdsOptions& options, runtime::ShutdownSignals& signals)
    : signals_(signals),
      domain_(Configured(options)),
      participant_(static_cast<dds_domainid_t>(domain_)),
      stop_(participant_),
      waitset_(participant_) {
  waitset_.Attach(stop_, kStopTag);
  signals_.Watch(stop_);
}

Session::~Session() {
  signals_.Unwatch();
}

void Session::Wait(dds::Duration timeout) {
  dds_attach_t triggered[16];
  waitset_.Wait(triggered, timeout);
}

std::vector<const TopicSpec*> SelectTopics(const std::vector<std::string>& names) {
  std::vector<const TopicSpec*> out;
  if (names.empty()) {
    for (const TopicSpec& t : ProjectTopics()) out.push_back(&t);
    return out;
  }
  for (const std::string& n : names) {
    const TopicSpec* t = FindProjectTopic(n);
    if (t == nullptr) {
      throw SpyError(kUsage,
                     "--topics: '" + n + "' is not a project topic (" + ProjectTopicNames() + ")");
    }
    bool dup = false;
    for (const TopicSpec* o : out) dup = dup || o == t;
    if (!dup) out.push_back(t);
  }
  return out;
}

}  // namespace formation::spy
