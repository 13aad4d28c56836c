// The endpoints of a node, each topic as one object. Inbound: one topic a
// node reads from named writers: its receive-path
// filter, its own topic entity (the filter installed before the reader is
// created), the reader, a read condition, the admission of the topic's rule
// (topic_rules.hpp), which denies a refused writer at this filter by itself,
// and the lookup of who wrote a sample. Subscription: a topic read without
// a filter. Outbound: a topic written. Each builds its parts in its
// constructor and removes them in its destructor in the order DDS needs.
// The DDS side of the node logic: it links Cyclone through
// formation_transport (the rest of nodes/ does not touch DDS).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <utility>

#include "formation_dds/qos_object.hpp"
#include "formation_dds/reader.hpp"
#include "formation_dds/waitset.hpp"
#include "formation_dds/writer.hpp"
#include "formation_nodes/admission.hpp"
#include "formation_transport/hostile.hpp"
#include "formation_transport/topics.hpp"

namespace formation::nodes {

template <class T>
class Inbound {
 public:
  /// How the topic is read.
  struct Params {
    dds::Qos topic_qos;      ///< the topic entity's profile (qos.hpp)
    dds::Qos reader_qos;     ///< the reader's profile (qos.hpp)
    std::size_t batch = 16;  ///< samples per take
    /// The filter's content check (rule.check kContent); unused for kWritersOnly.
    typename transport::SampleFilter<T>::CheckFn check;
  };

  /// `log` counts the filter's and the admission's refusals and must
  /// outlive this object.
  Inbound(const dds::Participant& participant, transport::RejectionLog& log, const TopicRule& rule,
          Params params)
      : admission_(rule, log, [this](WriterHandle writer) { filter_->Deny(writer); }) {
    const std::string name(rule.topic);
    if (rule.check == FilterCheck::kContent) {
      filter_ = std::make_unique<transport::SampleFilter<T>>(name, log, std::move(params.check));
    } else {
      filter_ = std::make_unique<transport::WriterFilter>(name, log);
    }
    topic_.emplace(
        transport::Filtered(transport::MakeTopic<T>(participant, params.topic_qos), *filter_));
    reader_.emplace(participant, *topic_, params.reader_qos, params.batch);
    condition_.emplace(*reader_);
  }
  /// The reader and its topic go before the filter Cyclone calls on them.
  ~Inbound() {
    condition_.reset();
    reader_.reset();
    topic_.reset();
  }
  Inbound(const Inbound&) = delete;
  Inbound& operator=(const Inbound&) = delete;

  dds::Reader<T>& reader() { return *reader_; }
  const dds::Reader<T>& reader() const { return *reader_; }
  dds::ReadCondition& condition() { return *condition_; }
  Admission& admission() { return admission_; }
  const Admission& admission() const { return admission_; }

  /// The participant of `writer` (a publication matched with this reader),
  /// if it is still matched (node thread only: WriterDirectory).
  std::optional<ParticipantKey> Lookup(WriterHandle writer) {
    return directory_.Lookup(reader_->Handle(), writer);
  }
  /// Who wrote the sample of `info`, for a name bound to `owner`.
  Source From(const dds_sample_info_t& info, const std::optional<ParticipantKey>& owner) {
    return Classify(Lookup(info.publication_handle), owner);
  }

 private:
  std::unique_ptr<transport::SampleFilterBase> filter_;
  Admission admission_;
  transport::WriterDirectory directory_;
  std::optional<dds::Topic<T>> topic_;
  std::optional<dds::Reader<T>> reader_;
  std::optional<dds::ReadCondition> condition_;
};

/// A topic read without a receive-path filter: its topic entity, the
/// reader, and the lookup of who wrote a sample.
template <class T>
class Subscription {
 public:
  Subscription(const dds::Participant& participant, const dds::Qos& qos, std::size_t batch) {
    topic_.emplace(transport::MakeTopic<T>(participant, qos));
    reader_.emplace(participant, *topic_, qos, batch);
  }
  ~Subscription() { reader_.reset(); }  // before its topic
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;

  dds::Reader<T>& reader() { return *reader_; }
  /// Who wrote the sample of `info`, for a name bound to `owner`.
  Source From(const dds_sample_info_t& info, const std::optional<ParticipantKey>& owner) {
    return Classify(directory_.Lookup(reader_->Handle(), info.publication_handle), owner);
  }

 private:
  transport::WriterDirectory directory_;
  std::optional<dds::Topic<T>> topic_;
  std::optional<dds::Reader<T>> reader_;
};

/// A topic written: its topic entity and the writer.
template <class T>
class Outbound {
 public:
  /// `topic_qos` for the topic entity, `writer_qos` for the writer (qos.hpp).
  Outbound(const dds::Participant& participant, const dds::Qos& topic_qos,
           const dds::Qos& writer_qos) {
    topic_.emplace(transport::MakeTopic<T>(participant, topic_qos));
    writer_.emplace(participant, *topic_, writer_qos);
  }
  ~Outbound() { writer_.reset(); }  // before its topic
  Outbound(const Outbound&) = delete;
  Outbound& operator=(const Outbound&) = delete;

  dds::Writer<T>& writer() { return *writer_; }
  const dds::Writer<T>& writer() const { return *writer_; }

 private:
  std::optional<dds::Topic<T>> topic_;
  std::optional<dds::Writer<T>> writer_;
};

}  // namespace formation::nodes
