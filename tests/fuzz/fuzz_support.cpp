#include "fuzz_support.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "formation_io/run_directory.hpp"
#include "formation_io/scenario_file.hpp"

namespace formation::fuzz {
namespace {

// Loopback only, no multicast, no peers, no participant index (ephemeral
// ports): the participant never talks to anything. It exists only to give
// the topics their sertypes.
constexpr const char* kPrivateDomainConfig =
    "<CycloneDDS><Domain Id=\"any\">"
    "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>none</ParticipantIndex></Discovery>"
    "<Tracing><Verbosity>severe</Verbosity><OutputFile>stderr</OutputFile></Tracing>"
    "</Domain></CycloneDDS>";
// Any id: with the configuration above nothing is bound to the domain's ports.
constexpr dds_domainid_t kPrivateDomain = 0;

dds_entity_t PrivateParticipant() {
  static const dds_entity_t participant = [] {
    const dds_entity_t domain = dds_create_domain(kPrivateDomain, kPrivateDomainConfig);
    if (domain < 0)
      Finding(std::string("fuzz harness: dds_create_domain: ") + dds_strretcode(domain));
    const dds_entity_t p = dds_create_participant(kPrivateDomain, nullptr, nullptr);
    if (p < 0) Finding(std::string("fuzz harness: dds_create_participant: ") + dds_strretcode(p));
    return p;
  }();
  return participant;
}

// The sertype Cyclone made for `descriptor`: a topic, a writer and a reader
// in the private participant; one sample written is delivered locally, and
// dds_takecdr hands back its serdata, which points at the sertype. The
// entities are never deleted, so the sertype lives as long as the process.
const ddsi_sertype* SertypeOf(const dds_topic_descriptor_t& descriptor) {
  const dds_entity_t participant = PrivateParticipant();
  std::string name =
      std::string("fuzz/") + descriptor.m_typename;  // "fuzz/formation_msgs__Mission"
  for (char& c : name) {
    if (c == ':') c = '_';
  }
  const dds_entity_t topic =
      dds_create_topic(participant, &descriptor, name.c_str(), nullptr, nullptr);
  if (topic < 0) Finding("fuzz harness: dds_create_topic " + name + ": " + dds_strretcode(topic));
  const dds_entity_t writer = dds_create_writer(participant, topic, nullptr, nullptr);
  const dds_entity_t reader = dds_create_reader(participant, topic, nullptr, nullptr);
  if (writer < 0 || reader < 0) Finding("fuzz harness: cannot create the endpoints of " + name);
  std::vector<unsigned char> zero(descriptor.m_size, 0);  // empty sequences, empty strings
  if (const dds_return_t rc = dds_write(writer, zero.data()); rc < 0) {
    Finding("fuzz harness: dds_write " + name + ": " + dds_strretcode(rc));
  }
  ddsi_serdata* serdata = nullptr;
  dds_sample_info_t info;
  if (dds_takecdr(reader, &serdata, 1, &info, DDS_ANY_STATE) != 1 || serdata == nullptr) {
    Finding("fuzz harness: no local delivery on " + name);
  }
  const ddsi_sertype* type = serdata->type;
  ddsi_sertype_ref(type);  // ours for good; the serdata goes back
  ddsi_serdata_unref(serdata);
  return type;
}

}  // namespace

void Finding(const std::string& what) {
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

bool SkipKnownFinding(const char* id, const std::string& what) {
  if (std::getenv("FORMATION_FUZZ_KNOWN_FINDINGS") == nullptr) return true;
  std::fprintf(stderr, "known finding %s: %s\n", id, what.c_str());
  return false;
}

CdrCodec::CdrCodec(const dds_topic_descriptor_t& descriptor)
    : descriptor_(&descriptor), type_(SertypeOf(descriptor)) {}

bool CdrCodec::Decode(const std::uint8_t* data, std::size_t size, void* sample) const {
  // Cyclone copies the bytes into the serdata; the iovec is only read.
  ddsrt_iovec_t iov;
  iov.iov_base = const_cast<std::uint8_t*>(data);
  iov.iov_len = size;
  if (size < 4 || data == nullptr) return false;  // what from_ser does for a short payload
  ddsi_serdata* serdata = ddsi_serdata_from_ser_iov(type_, SDK_DATA, 1, &iov, size);
  if (serdata == nullptr) return false;
  const bool ok = ddsi_serdata_to_sample(serdata, sample, nullptr, nullptr);
  ddsi_serdata_unref(serdata);
  return ok;
}

std::vector<std::uint8_t> CdrCodec::Encode(const void* sample) const {
  ddsi_serdata* serdata = ddsi_serdata_from_sample(type_, SDK_DATA, sample);
  if (serdata == nullptr) return {};
  std::vector<std::uint8_t> out(ddsi_serdata_size(serdata));
  ddsi_serdata_to_ser(serdata, 0, out.size(), out.data());
  ddsi_serdata_unref(serdata);
  return out;
}

void CdrCodec::FreeContents(void* sample) const {
  dds_sample_free(sample, descriptor_, DDS_FREE_CONTENTS);
}

const Scenario& ReferenceScenario() {
  static const Scenario scenario = io::ParseScenario(R"(name: fuzz_reference
kind: integrated
duration_s: 30.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
agent: {max_speed_mps: 1.5}
avoidance: {k_oa: 1.0, tau_per_m: 0.05, k_p: 3.3, entry_force: damping}
centre:
  position_m: [4.0, 5.0]
  law: {kind: constant, force_N: [6.0, 6.0]}
obstacles:
  - {id: 1, shape: rectangle, centre_m: [16.0, 19.4], half_extent_m: [3.0, 3.0], influence_m: 3.0}
robots:
  - {id: 1, position_m: [5.0, 5.0], heading_rad: 0.0}
  - {id: 2, position_m: [2.0, 4.0], heading_rad: 0.0}
  - {id: 3, position_m: [4.0, 4.0], heading_rad: 0.0}
  - {id: 4, position_m: [5.0, 1.0], heading_rad: 0.0}
schedule: {hold_s: 0.02, batch_s: 0.5, generation_s: 0.2, waypoint_period_s: 0.05}
)",
                                                     "fuzz_reference.yaml");
  return scenario;
}

double ByteReader::Double() {
  unsigned char bytes[sizeof(double)] = {};
  for (unsigned char& b : bytes) {
    if (pos_ < size_) b = data_[pos_++];
  }
  double x;
  std::memcpy(&x, bytes, sizeof x);
  return x;
}

void CheckNumberFormat(double x) {
  const std::string line = io::EventLine(x, 0, "e", "");
  const std::string ours = line.substr(0, line.find(','));
  char expected[64];
  std::snprintf(expected, sizeof expected, "%.10g", x);
  if (ours != expected) {
    char bits[40];
    std::uint64_t u;
    std::memcpy(&u, &x, sizeof u);
    std::snprintf(bits, sizeof bits, "0x%016llx", static_cast<unsigned long long>(u));
    Finding(std::string("number format: bits ") + bits + " printed as '" + ours +
            "', %.10g gives '" + expected + "'");
  }
}

}  // namespace formation::fuzz
