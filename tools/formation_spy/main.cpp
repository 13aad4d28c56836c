// formation_spy: inspect, record and replay the DDS traffic of a run
// (docs/inspection.md). Built on the Cyclone DDS C API through
// formation_transport.
#include <csignal>
#include <cstdio>

#include "commands.hpp"
#include "formation_dds/error.hpp"
#include "formation_runtime/node_runtime.hpp"

namespace {

constexpr const char* kExitCodes =
    "Exit codes: 0 done; 1 DDS, I/O or data error; 2 bad command line; 3 timeout (nothing\n"
    "found, or the condition was not met in time); 4 the topic exists but its type cannot be\n"
    "decoded; 130 interrupted (SIGINT/SIGTERM) before the command finished.";

}  // namespace

int main(int argc, char** argv) {
  namespace spy = formation::spy;
  // First: SIGINT/SIGTERM are handled by a thread (DDS threads inherit the mask).
  formation::runtime::ShutdownSignals signals;
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout pipe is an EPIPE error, handled as a normal end

  CLI::App app{
      "formation_spy: inspect the DDS domain of a formation run (any DDS application for `list`),\n"
      "echo, record, rebuild and replay the project's topics, and serve them to a live view.\n"
      "Joins the domain with the loopback configuration, as the nodes do, unless CYCLONEDDS_URI\n"
      "is set.",
      "formation_spy"};
  app.footer(kExitCodes);
  app.require_subcommand(1, 1);

  spy::ListOptions list_o;
  CLI::App* list = app.add_subcommand(
      "list",
      "participants (host, process, pid) and every topic with its type, writers, readers and QoS");
  spy::AddListOptions(*list, list_o);

  spy::EchoOptions echo_o;
  CLI::App* echo = app.add_subcommand(
      "echo",
      "print samples of a project topic as JSON lines (IDL field names + source_timestamp_ns)");
  spy::AddEchoOptions(*echo, echo_o);

  spy::WaitForOptions wait_o;
  CLI::App* wait_for =
      app.add_subcommand("wait-for", "exit 0 once N robot processes are alive (for scripts)");
  spy::AddWaitForOptions(*wait_for, wait_o);

  spy::RecordOptions record_o;
  CLI::App* record = app.add_subcommand(
      "record",
      "write every project topic to DIR/<topic>.jsonl plus DIR/recording.json, or (--format "
      "mcap) to one MCAP file");
  spy::AddRecordOptions(*record, record_o);

  spy::RebuildOptions rebuild_o;
  CLI::App* rebuild = app.add_subcommand(
      "rebuild", "rebuild a run directory (trajectory.csv, events.csv, ...) from a recording");
  spy::AddRebuildOptions(*rebuild, rebuild_o);

  spy::ConvertOptions convert_o;
  CLI::App* convert = app.add_subcommand(
      "convert", "a recording directory to an MCAP file, or an MCAP recording back to a directory");
  spy::AddConvertOptions(*convert, convert_o);

  spy::ReplayOptions replay_o;
  CLI::App* replay = app.add_subcommand(
      "replay", "republish a recording with its original timing scaled by --rate");
  spy::AddReplayOptions(*replay, replay_o);

  spy::ServeOptions serve_o;
  CLI::App* serve = app.add_subcommand(
      "serve",
      "live view: the run's topics over the Foxglove WebSocket protocol and a web page, one port");
  spy::AddServeOptions(*serve, serve_o);

  for (CLI::App* sub : {list, echo, wait_for, record, rebuild, convert, replay, serve})
    sub->footer(kExitCodes);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? spy::kOk : spy::kUsage;
  }

  const std::string name = app.get_subcommands().front()->get_name();
  try {
    if (*list) return spy::RunList(list_o, signals);
    if (*echo) return spy::RunEcho(echo_o, signals);
    if (*wait_for) return spy::RunWaitFor(wait_o, signals);
    if (*record) return spy::RunRecord(record_o, signals);
    if (*rebuild) return spy::RunRebuild(rebuild_o);
    if (*convert) return spy::RunConvert(convert_o);
    if (*replay) return spy::RunReplay(replay_o, signals);
    if (*serve) return spy::RunServe(serve_o, signals);
  } catch (const spy::OutputClosed&) {
    return spy::kOk;
  } catch (const spy::SpyError& e) {
    std::fprintf(stderr, "formation_spy %s: %s\n", name.c_str(), e.what());
    return e.code();
  } catch (const formation::dds::DdsError& e) {
    std::fprintf(stderr, "formation_spy %s: DDS error: %s\n", name.c_str(), e.what());
    return spy::kFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation_spy %s: %s\n", name.c_str(), e.what());
    return spy::kFailure;
  }
  return spy::kUsage;
}
