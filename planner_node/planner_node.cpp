// planner_node: the high-level planning layer of a multi-process run. It
// publishes the mission — the formation parameters, the virtual centre's
// force law (or waypoints) and its initial state — as a TRANSIENT_LOCAL
// sample that every robot, present or late, receives, and stays on the
// domain until the world has finished. Robots keep the last mission they
// received if the planner dies.
#include <spdlog/spdlog.h>

#include <chrono>

#include "formation_io/command_line.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_nodes/admission.hpp"
#include "formation_runtime/node_runtime.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/hostile.hpp"
#include "formation_transport/transport.hpp"
#ifdef FORMATION_WITH_PYTHON
#include "python_law.hpp"
#endif

namespace {

using namespace formation;
namespace tp = formation::transport;
namespace runtime = formation::runtime;
namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

struct PlannerOptions {
  std::string scenario_path;  ///< scenario YAML: the mission to publish
  runtime::NodeOptions node;
};

int Run(const Scenario& scenario, const PlannerOptions& options,
        runtime::ShutdownSignals& signals) {
  dds::Participant participant(options.node.domain);
  // The planner reads no per-step topic: a reader of world_tick would make
  // every tick go to one more reliable reader and wake this process at
  // every step (docs/benchmarks.md), for nothing the mission needs. It
  // learns that the run is over from the world's ready announcement
  // (withdrawn when the world exits) and from the world's obstacle set,
  // whose writer offers the run's liveliness lease: its instance goes not
  // alive within about a lease of a world that exits or crashes.
  // Hostile input (docs/multiprocess.md, "Hostile input"): only the participant that
  // announced "world" counts; anyone else's obstacle samples are counted.
  tp::RejectionLog rejections;
  // Only the world's obstacle set counts (nodes/topic_rules.hpp).
  nodes::Admission admission(nodes::topic_rules::kObstaclesAtPlanner, rejections);
  tp::WriterDirectory directory;
  auto mission_topic = tp::MakeTopic<formation_msgs_Mission>(participant);
  auto obstacle_topic = tp::MakeTopic<formation_msgs_ObstacleSet>(participant);
  dds::Writer<formation_msgs_Mission> mission_writer(participant, mission_topic,
                                                     tp::qos::Mission());
  dds::Reader<formation_msgs_ObstacleSet> obstacle_reader(
      participant, obstacle_topic, tp::qos::ObstacleSetReader(options.node.lease()), 8);
  dds::ReadCondition obstacle_condition(obstacle_reader);
  dds::GuardCondition shutdown(participant);
  dds::WaitSet waitset(participant);
  waitset.Attach(obstacle_condition, 1);
  waitset.Attach(shutdown, 2);
  const runtime::ScopedWatch watch(signals, shutdown);
  tp::Barrier barrier(participant, "planner", "planner");
  barrier.SetRejectionLog(&rejections);

  // Stage 1: the mission (kept by DDS for late joiners).
  std::vector<formation_msgs_Waypoint> waypoints;
  mission_writer.Write(tp::MissionFromScenario(scenario, waypoints));
  barrier.Announce();
  spdlog::info("mission published: alpha {} m, centre law {}, {} waypoints",
               scenario.navigation.formation.alpha_m,
               static_cast<int>(scenario.navigation.centre_law.kind), waypoints.size());

  // Stage 2: stay until the world has come and gone. Both signs are
  // TRANSIENT_LOCAL, so a planner started late (a restart mid-run) gets them
  // at once. A crashed world's announcement would stay until its
  // participant's lease (10 s) expires; its obstacle set goes within the
  // run's lease.
  bool world_announced = false, world_left = false;
  const char* how = "";
  const Clock::time_point give_up = Clock::now() + options.node.startup_timeout();
  dds_attach_t triggered[2];
  while (true) {
    if (signals.Requested()) throw runtime::Interrupted();
    barrier.Poll();
    const auto world = barrier.Owner("world");
    obstacle_reader.Take([&](const formation_msgs_ObstacleSet&, const dds_sample_info_t& info) {
      // Looked up at once: a writer is found (and remembered) while matched.
      const auto writer = directory.Lookup(obstacle_reader.Handle(), info.publication_handle);
      if (admission.Data(nodes::Classify(writer, world), info.publication_handle, 0, 0, 0) ==
          nodes::Verdict::kRejectDeny) {
        return;  // another participant's: counted as an impostor's
      }
      // The world's obstacle set gone (instance not alive; the sample may
      // still carry the set if it was never read). A short run can come and
      // go between two polls: its announcement and writers are then gone
      // when read, so the world is never bound and the writer cannot be
      // looked up; that counts too, as a writer that is gone does for the
      // world's robot outputs (without --secure an outsider's obstacle
      // writer leaving first could make the planner leave early; the
      // robots keep the mission they hold).
      if (!dds::IsAlive(info)) world_left = true;
    });
    const bool announced_now = barrier.Ready().count("world") > 0;
    if (announced_now && !world_announced)
      spdlog::debug("the world is on the domain (ready announcement)");
    if (world_announced && !announced_now) {
      how = "its ready announcement was withdrawn";
      break;
    }
    if (world_left) {
      how = "its obstacle writer is gone";
      break;
    }
    if (barrier.Departed("world")) {  // a run that came and went between two polls
      how = "its ready announcement was withdrawn";
      break;
    }
    world_announced = world_announced || announced_now;
    if (!world_announced && Clock::now() > give_up) {
      // The world announces "world" once every robot is matched, but
      // "world/present" at once: while it is up, say whom it waits for.
      const std::string within = " within " + std::to_string(options.node.startup_timeout_s) + " s";
      const bool up = barrier.Present("world");
      if (!up && !barrier.Departed("world/present")) {
        throw std::runtime_error("no world_node on the domain" + within +
                                 " (no announcement of 'world/present' seen)");
      }
      std::vector<std::string> robots;
      for (const RobotSpec& r : scenario.robots) {
        robots.push_back(tp::Barrier::RobotNodeName(r.id));
      }
      const std::string missing = tp::Barrier::FormatMissing(barrier.NotPresent(robots));
      throw std::runtime_error(
          std::string(up ? "world_node is on the domain but has not started"
                         : "world_node left without starting") +
          within + ": it waits for every robot; " +
          (missing.empty()
               ? "all on the domain as seen from here (its log names who is not matched)"
               : missing + " as seen from here"));
    }
    // Woken by the obstacle topic's changes; the ready topic is polled.
    waitset.Wait(triggered, runtime::timing::kWatchPeriod);
  }
  spdlog::info("the world has finished ({}); leaving", how);
  mission_writer.WaitForAcks(std::chrono::seconds(1));
  spdlog::info("rejected samples: {}", rejections.Summary());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  runtime::ShutdownSignals signals;
  PlannerOptions options;
  CLI::App app{
      "planner_node: publishes the mission of a multi-process formation run (formation\n"
      "parameters, the virtual centre's force law or waypoints) and stays until the world ends."};
  app.add_option("scenario", options.scenario_path, "scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  runtime::AddNodeOptions(app, options.node);
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc, argv)) return *exit_code;
  runtime::SetUpLogging("planner", options.node.log_level);
#ifdef FORMATION_WITH_PYTHON
  // The scenario is checked here as in every robot: a Python law's params
  // against its class (the interpreter starts only for such a law).
  formation::python::RegisterPythonLaws();
#endif
  return runtime::RunWithExitCodes<io::ScenarioError>([&] {
    const Scenario scenario = io::LoadScenario(options.scenario_path);
    runtime::ConfigureTransport(options.node, static_cast<int>(scenario.robots.size()));
    return Run(scenario, options, signals);
  });
}
