// planner_node: the high-level planning layer of a multi-process run. It
// publishes the mission — the formation parameters, the virtual centre's
// force law (or waypoints) and its initial state — as a TRANSIENT_LOCAL
// sample that every robot, present or late, receives, and stays on the
// domain until the world has finished. Robots keep the last mission they
// received if the planner dies.
#include <spdlog/spdlog.h>

#include <chrono>

#include "formation_io/scenario_file.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/hostile.hpp"
#include "formation_transport/node_runtime.hpp"
#include "formation_transport/transport.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;
using Clock = std::chrono::steady_clock;

struct PlannerOptions {
  std::string scenario_path;  ///< scenario YAML: the mission to publish
  tp::NodeOptions node;
};

struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted by a signal") {}
};

int Run(const Scenario& scenario, const PlannerOptions& options, tp::ShutdownSignals& signals) {
  tp::Participant participant(options.node.domain);
  // Hostile input (README, "Hostile input"): invalid ticks are dropped
  // before the history, and only the participant that announced "world"
  // may tell the planner that the run goes on or has ended.
  tp::RejectionLog rejections;
  const std::string tick_name(tp::kWorldTickTopic);
  tp::SampleFilter<formation_msgs_WorldTick> tick_filter(tick_name, rejections, tp::CheckWorldTick);
  tp::WriterDirectory directory;
  auto mission_topic = tp::MakeTopic<formation_msgs_Mission>(participant);
  auto tick_topic = tp::MakeTopic<formation_msgs_WorldTick>(
      participant, tp::qos::WorldTick(options.node.lease()));
  tick_filter.Install(tick_topic.Handle());
  tp::Writer<formation_msgs_Mission> mission_writer(participant, mission_topic, tp::qos::Mission());
  tp::Reader<formation_msgs_WorldTick> tick_reader(
      participant, tick_topic, tp::qos::WorldTickReader(options.node.lease()), 8);
  tp::ReadCondition tick_condition(tick_reader);
  tp::GuardCondition shutdown(participant);
  tp::WaitSet waitset(participant);
  waitset.Attach(tick_condition, 1);
  waitset.Attach(shutdown, 2);
  const tp::ScopedWatch watch(signals, shutdown);
  tp::Barrier barrier(participant, "planner", "planner");
  barrier.SetRejectionLog(&rejections);

  // Stage 1: the mission (kept by DDS for late joiners).
  std::vector<formation_msgs_Waypoint> waypoints;
  mission_writer.Write(tp::MissionFromScenario(scenario, waypoints));
  barrier.Announce();
  spdlog::info("mission published: alpha {} m, centre law {}, {} waypoints",
               scenario.navigation.formation.alpha_m,
               static_cast<int>(scenario.navigation.centre_law.kind), waypoints.size());

  // Stage 2: stay until the world has come and gone. A planner started
  // late (a restart mid-run) may match the world's tick writer only near the
  // end of the run and never get a tick: the world's TRANSIENT_LOCAL ready
  // announcement, which it holds until it exits, tells that it is there (and
  // its disposal that it has gone).
  bool world_seen = false, world_announced = false;
  long long last_step = -1;
  const Clock::time_point give_up = Clock::now() + options.node.startup_timeout();
  dds_attach_t triggered[4];
  while (true) {
    if (signals.Requested()) throw Interrupted();
    bool gone = false;
    barrier.Poll();
    const auto world = barrier.Owner("world");
    tick_reader.Take([&](const formation_msgs_WorldTick& t, const dds_sample_info_t& info) {
      // Before the world has announced itself its ticks cannot be told
      // from an outsider's: they are ignored (the announcement suffices).
      const auto writer = directory.Lookup(tick_reader.Handle(), info.publication_handle);
      if (!world || !writer) return;
      if (*writer != *world) {
        rejections.Count(tick_name, tp::kImpostor);
        tick_filter.Deny(info.publication_handle);
        return;
      }
      if (info.valid_data) {
        world_seen = true;
        last_step = t.step;
      } else if (!tp::IsAlive(info)) {
        gone = true;
      }
    });
    const bool world_matched =
        world && tp::WriterDirectory::MatchedParticipants(tick_reader.Handle()).count(*world) > 0;
    const bool announced_now = barrier.Ready().count("world") > 0;
    if (announced_now && !world_announced)
      spdlog::debug("the world is on the domain (ready announcement)");
    const bool withdrawn = world_announced && !announced_now;
    world_announced = world_announced || announced_now;
    if (withdrawn || (world_seen && (gone || !world_matched))) break;
    if (!world_seen && !world_announced && Clock::now() > give_up) {
      throw std::runtime_error("no world_node ticked within " +
                               std::to_string(options.node.startup_timeout_s) + " s");
    }
    waitset.Wait(triggered, std::chrono::milliseconds(200));
  }
  spdlog::info("the world has finished (last tick {}); leaving", last_step);
  mission_writer.WaitForAcks(std::chrono::seconds(1));
  spdlog::info("rejected samples: {}", rejections.Summary());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  tp::ShutdownSignals signals;
  PlannerOptions options;
  CLI::App app{
      "planner_node: publishes the mission of a multi-process formation run (formation\n"
      "parameters, the virtual centre's force law or waypoints) and stays until the world ends."};
  app.add_option("scenario", options.scenario_path, "scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  tp::AddNodeOptions(app, options.node);
  CLI11_PARSE(app, argc, argv);
  tp::SetUpLogging("planner", options.node.log_level);
  try {
    const Scenario scenario = io::LoadScenario(options.scenario_path);
    tp::ConfigureTransport(options.node, static_cast<int>(scenario.robots.size()));
    return Run(scenario, options, signals);
  } catch (const io::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const Interrupted& e) {
    spdlog::warn("{}: stopping", e.what());
    return 130;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
