#include "formation_launch/run_scenario.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>

#include "formation_io/scenario_file.hpp"
#include "formation_launch/domain_lock.hpp"
#include "formation_launch/participant_plan.hpp"
#include "formation_launch/supervisor.hpp"

namespace formation::launch {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void Die(const std::string& message) {
  throw UsageError(message);
}

/// A positive number as the shell script accepted it (digits, one point,
/// an exponent): nothing if `text` is not one.
std::optional<double> PositiveNumber(const std::string& text) {
  static const std::regex kNumber("^[0-9]*\\.?[0-9]+([eE][-+]?[0-9]+)?$");
  if (!std::regex_match(text, kNumber)) return std::nullopt;
  const double x = std::strtod(text.c_str(), nullptr);
  if (!(x > 0) || !std::isfinite(x)) return std::nullopt;
  return x;
}

std::vector<std::string> SplitCommas(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

std::string Join(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? separator : "") + items[i];
  return out;
}

bool Executable(const std::string& path) {
  return ::access(path.c_str(), X_OK) == 0;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Tail(const std::string& path, int lines) {
  std::vector<std::string> all;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) all.push_back(line);
  const std::size_t from = all.size() > static_cast<std::size_t>(lines) ? all.size() - lines : 0;
  return Join(std::vector<std::string>(all.begin() + from, all.end()), "\n");
}

std::optional<ino_t> Inode(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return st.st_ino;
}

/// One host of a --netns run: its namespace, global IPv4 address and interface.
struct Host {
  std::string netns;
  std::string address;
  std::string device;
};

Host ReadHost(const std::string& netns) {
  std::string text;
  const int rc =
      RunForOutput({"ip", "-n", netns, "-o", "-4", "addr", "show", "scope", "global"}, text);
  if (rc != 0) {
    Die("--netns: cannot read the addresses of network namespace '" + netns +
        "' (does it exist? root?)");
  }
  // "2: veth0    inet 10.0.0.1/24 brd ... scope global veth0"
  std::istringstream line(text.substr(0, text.find('\n')));
  std::string index, device, family, cidr;
  line >> index >> device >> family >> cidr;
  if (cidr.empty()) Die("--netns: network namespace '" + netns + "' has no global IPv4 address");
  return {netns, cidr.substr(0, cidr.find('/')), device};
}

/// Output of a function of launch_scripts/secure_env.sh (the shell library
/// the security tests share), or nothing if it fails.
std::optional<std::string> SecureEnv(const std::string& source_dir,
                                     const std::vector<std::string>& call) {
  std::vector<std::string> argv = {"bash", "-c", ". \"$0\"/launch_scripts/secure_env.sh && \"$@\"",
                                   source_dir};
  argv.insert(argv.end(), call.begin(), call.end());
  std::string out;
  if (RunForOutput(argv, out) != 0) return std::nullopt;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

}  // namespace

int RunScenario(const RunOptions& o) {
  const std::string& root = o.source_dir;
  const std::string& build = o.build_dir;
  // --- The options, checked before anything is made or started.
  if (!o.pace.empty()) {
    if (o.realtime) {
      Die("--pace and --realtime exclude each other: --pace X paces a deterministic lockstep run, "
          "--realtime runs on the wall clock");
    }
    if (!PositiveNumber(o.pace)) Die("--pace needs a positive number (got '" + o.pace + "')");
  }
  if (!fs::is_regular_file(o.scenario)) Die("no such scenario file: " + o.scenario);
  if (o.exchange != "" && o.exchange != "direct" && o.exchange != "relay") {
    Die("--exchange needs direct or relay (got '" + o.exchange + "')");
  }
  if (o.exchange == "relay" && o.realtime) {
    Die("--exchange relay and --realtime exclude each other: the world relays the states of step "
        "k-1 in tick k, a lockstep exchange (--pace X paces it by the wall clock)");
  }
  const std::string spy = build + "/tools/formation_spy/formation_spy";
  if (o.view_port != -1) {
    if (o.view_port < 1 || o.view_port > 65535) {
      Die("--view: port must be 1-65535 (got " + std::to_string(o.view_port) + ")");
    }
    if (!o.secure.empty()) {
      Die("--view and --secure exclude each other (the bridge has no identity of its own)");
    }
    if (!Executable(spy)) Die("--view needs " + spy + ": build first (launch_scripts/build.sh)");
  }
  const auto lease = PositiveNumber(o.lease_s);
  if (!lease) Die("--lease needs a positive number of seconds (got '" + o.lease_s + "')");
  if (!PositiveNumber(o.startup_s)) {
    Die("--startup-timeout needs a positive number of seconds (got '" + o.startup_s + "')");
  }
  const double startup = *PositiveNumber(o.startup_s);
  std::optional<long long> timeout;
  if (!o.timeout_s.empty()) {
    if (!std::regex_match(o.timeout_s, std::regex("^[0-9]+$")) || std::stoll(o.timeout_s) <= 0) {
      Die("--timeout needs a positive whole number of seconds (got '" + o.timeout_s + "')");
    }
    timeout = std::stoll(o.timeout_s);
  }
  for (const char* b : {"world_node", "planner_node", "robot_node"}) {
    const std::string path = build + "/" + b + "/" + b;
    if (!Executable(path)) Die("missing " + path + ": build first (launch_scripts/build.sh)");
  }
  const std::string name = fs::path(o.scenario).stem().string();
  const std::string out = o.out.empty() ? root + "/runs/" + name : o.out;
  if (fs::exists(out) && !o.force) {
    Die("run directory " + out + " exists (nothing started; --force replaces it)");
  }

  // --- The scenario: a bad one is refused before anything is created or
  // started (world_node prints FILE:LINE:COLUMN: KEY: problem, and checks
  // what only the nodes can, e.g. a Python law's params); then read here
  // with the same loader.
  std::vector<std::string> rt, ex;
  if (o.realtime) rt = {"--realtime"};
  if (!o.exchange.empty()) ex = {"--exchange", o.exchange};
  {
    std::vector<std::string> gate = {build + "/world_node/world_node", o.scenario, "--check",
                                     "--log-level", o.log_level};
    gate.insert(gate.end(), rt.begin(), rt.end());
    gate.insert(gate.end(), ex.begin(), ex.end());
    std::string ignored;
    if (RunForOutput(gate, ignored) != 0) {
      Die("bad scenario or options: " + o.scenario + " (nothing started)");
    }
  }
  Scenario scenario;
  try {
    scenario = io::LoadScenario(o.scenario);
    io::ApplyExchange(scenario, o.exchange, o.realtime);
  } catch (const io::ScenarioError& e) {
    std::cerr << e.what() << "\n";
    Die("bad scenario or options: " + o.scenario + " (nothing started)");
  }
  std::vector<int> ids;
  for (const RobotSpec& r : scenario.robots) ids.push_back(r.id);
  if (ids.empty()) Die("no robots in " + o.scenario);
  if (!timeout) {
    // Lockstep takes up to 4x the simulated time, real time 1x, --pace X 1/X.
    const double factor = o.realtime ? 1.0 : (o.pace.empty() ? 4.0 : 1.0 / *PositiveNumber(o.pace));
    timeout = static_cast<long long>(startup + 120 + scenario.duration_s * factor + 0.999);
    // --view in lockstep: the page may pause the run (docs/viewer.md, "Run
    // control") for as long as the user likes, so no default limit then.
    if (o.view_port != -1 && !o.realtime) timeout = 315360000;
  }
  // Grace for the others once the world has ended: three leases and a second.
  const double grace_s = 3 * *lease + 1;
  auto wanted = [&](const std::string& process) {
    return o.only.empty() || ("," + o.only + ",").find("," + process + ",") != std::string::npos;
  };

  // --- Discovery plan: which host each process runs on, its participant
  // index there and where it announces itself (transport/config/launch.xml;
  // docs/dds.md, "Start-up of large teams").
  if (o.discovery != "mesh" && o.discovery != "hub" && o.discovery != "auto") {
    Die("--discovery needs mesh, hub or auto (got '" + o.discovery + "')");
  }
  const bool relay_run = scenario.network.exchange == ExchangeMode::kRelay;
  const char* uri_env = std::getenv("CYCLONEDDS_URI");
  const std::string user_uri = uri_env != nullptr ? uri_env : "";
  std::string discovery = o.discovery;
  if (discovery == "auto") discovery = relay_run && user_uri.empty() ? "hub" : "mesh";
  if (discovery != "mesh" && !relay_run) {
    Die("--discovery hub needs a relay run (--exchange relay): direct robots read every peer's "
        "output, so they must discover each other");
  }
  std::vector<Host> hosts;
  if (!o.netns.empty()) {
    if (!o.only.empty())
      Die("--netns and --only exclude each other (--netns places every process itself)");
    if (o.view_port != -1) {
      Die("--netns and --view exclude each other (the bridge would listen inside the first "
          "namespace)");
    }
    for (const std::string& ns : SplitCommas(o.netns)) hosts.push_back(ReadHost(ns));
  }
  const int n_hosts = std::max<int>(1, static_cast<int>(hosts.size()));
  const bool planned = discovery == "hub" || !o.netns.empty();
  if (planned && !user_uri.empty()) {
    Die("--discovery hub and --netns make every process's configuration: unset CYCLONEDDS_URI");
  }
  const ParticipantPlan plan = MakeParticipantPlan(ids, n_hosts);
  if (planned && !plan.Fits()) {
    Die(std::to_string(ids.size()) + " robots need " + std::to_string(plan.per_host + 3) +
        " participant indices on one host (at most " + std::to_string(kMaxParticipantIndex + 1) +
        ": spread them with --netns)");
  }
  std::vector<std::string> addresses;
  for (const Host& h : hosts) addresses.push_back(h.address);
  const std::string all_peers = hosts.empty() ? "127.0.0.1" : Join(addresses, ",");
  const std::string launch_xml = "file://" + root + "/transport/config/launch.xml";

  // --- --secure: every process's CYCLONEDDS_URI (the base configuration
  // plus its own Domain/Security element), all made before anything starts.
  std::map<std::string, std::string> secure_uri;
  if (!o.secure.empty()) {
    const std::string base = planned ? launch_xml : user_uri;
    const auto plugins = SecureEnv(root, {"formation_secure_plugin_dir"});
    if (!plugins) Die("--secure: no DDS Security plugins");
    ::setenv("FORMATION_SECURITY_PLUGIN_DIR", plugins->c_str(), 1);
    std::vector<std::string> names = {"world", "planner"};
    for (int id : ids) names.push_back("robot_" + std::to_string(id));
    for (const std::string& n : names) {
      if (!wanted(n)) continue;
      const auto uri = SecureEnv(root, {"formation_secure_uri", o.secure, n, base});
      if (!uri) {
        Die("--secure " + o.secure + ": no usable identity for " + n +
            " (nothing started; make it with launch_scripts/make_security.sh " + o.secure +
            " --scenario " + o.scenario + ")");
      }
      secure_uri[n] = *uri;
    }
  }

  // --- A private DDS domain: the first one whose lock is free (held until
  // the run ends, and by the processes while they live).
  std::optional<DomainLock> lock;
  int domain = 0;
  if (o.domain.empty()) {
    lock = DomainLock::TakeFree();
    if (!lock) Die("no free DDS domain");
    domain = lock->domain();
  } else {
    if (!std::regex_match(o.domain, std::regex("^[0-9]+$"))) {
      Die("--domain needs a number (got '" + o.domain + "')");
    }
    domain = std::stoi(o.domain);
  }
  // Fixed participant indices (discovery hub, --netns) bind their ports or
  // fail: keep them below the kernel's ephemeral range, where any socket of
  // the host may hold a port at random.
  if (planned) {
    int ephemeral_low = 32768;
    std::ifstream range("/proc/sys/net/ipv4/ip_local_port_range");
    range >> ephemeral_low;
    if (plan.TopPort(domain) >= ephemeral_low) {
      Die("DDS domain " + std::to_string(domain) + ": the participant indices 0-" +
          std::to_string(plan.max_index) + " of discovery " + discovery + " use ports up to " +
          std::to_string(plan.TopPort(domain)) + ", inside the ephemeral range from " +
          std::to_string(ephemeral_low) + "; use --domain " +
          std::to_string(HighestDomainBelow(ephemeral_low, plan.max_index)) + " or lower");
    }
  }

  // --- The logs: OUT.logs while the run goes on, OUT/logs once the world
  // has committed the run directory (renamed OUT.partial to OUT).
  std::string logs = out + ".logs";
  fs::remove_all(logs);
  fs::create_directories(logs);
  fs::create_directories(fs::absolute(out).parent_path());
  const std::string t0 = logs + "/.t0";  // a core newer than this is of this run
  std::ofstream(t0).close();
  const std::optional<ino_t> out_before = Inode(out);
  auto committed = [&] {
    const auto now = Inode(out);
    return fs::is_directory(out) && now && now != out_before;
  };
  auto move_logs = [&] {
    if (committed() && logs != out + "/logs") {
      fs::remove_all(out + "/logs");
      fs::rename(logs, out + "/logs");
      logs = out + "/logs";
    }
  };
  EnableCores();
  const CorePolicy cores = CorePolicy::OfThisMachine(t0);

  Team team;
  InstallInterruptHandlers();
  std::ofstream pids(logs + "/pids", std::ios::app);
  std::vector<std::string> started;
  const std::vector<std::string> common = {
      "--domain",  std::to_string(domain), "--lease",  o.lease_s, "--startup-timeout",
      o.startup_s, "--log-level",          o.log_level};
  auto start = [&](const std::string& process, std::vector<std::string> command, Role role) {
    if (!wanted(process)) return;
    ProcessSpec spec;
    spec.name = process;
    spec.exe = command[0];
    spec.log_path = logs + "/" + process + ".log";
    if (planned) {
      const Placement& at = plan.Of(process);
      std::string peers = all_peers, topics = "true";
      if (discovery == "hub" && process.rfind("robot_", 0) == 0) {
        // Only the world's and the planner's discovery ports (indices 0 and 1 on the first host).
        const std::string hub = hosts.empty() ? "127.0.0.1" : hosts[0].address;
        peers = hub + ":" + std::to_string(DiscoveryPort(domain, 0)) + "," + hub + ":" +
                std::to_string(DiscoveryPort(domain, 1));
        topics = "false";
      }
      spec.env = {
          "CYCLONEDDS_URI=" + launch_xml,
          "FORMATION_DDS_INTERFACE=" + (hosts.empty() ? std::string("lo") : hosts[at.host].device),
          "FORMATION_DDS_INDEX=" + std::to_string(at.index),
          "FORMATION_DDS_MAX_INDEX=" + std::to_string(plan.max_index),
          "FORMATION_DDS_TOPICS=" + topics,
          "FORMATION_DDS_PEERS=" + peers};
      if (!hosts.empty()) {
        // ip netns exec execs the command in the namespace: the pid is the node's.
        command.insert(command.begin(), {"ip", "netns", "exec", hosts[at.host].netns});
      }
    }
    if (secure_uri.contains(process)) spec.env.push_back("CYCLONEDDS_URI=" + secure_uri[process]);
    spec.argv = std::move(command);
    const Process& p = team.Start(spec, role);
    pids << process << " " << p.pid() << std::endl;
    started.push_back(process);
  };

  // --view: the bridge joins the domain first and the run starts only once
  // it listens, so it sees every tick.
  if (o.view_port != -1) {
    start("view",
          {spy, "serve", "--domain", std::to_string(domain), "--port", std::to_string(o.view_port),
           "--scenario", o.scenario},
          Role::kBystander);
    const std::string view_log = logs + "/view.log";
    bool listening = false;
    for (int i = 0; i < 100 && !listening; ++i) {
      listening = ReadFile(view_log).find("open http://") != std::string::npos;
      if (listening || !team.processes().back().Running()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    listening = listening || ReadFile(view_log).find("open http://") != std::string::npos;
    if (!listening) {
      Die("--view: formation_spy serve did not start (nothing else started): " + Tail(view_log, 3));
    }
    std::cout << "run_scenario: live view: open http://127.0.0.1:" << o.view_port
              << "/ (Foxglove/Lichtblick: ws://127.0.0.1:" << o.view_port << ")" << std::endl;
  }
  std::vector<std::string> world = {build + "/world_node/world_node", o.scenario, "--out", out};
  world.insert(world.end(), common.begin(), common.end());
  world.insert(world.end(), rt.begin(), rt.end());
  world.insert(world.end(), ex.begin(), ex.end());
  if (!o.plots) world.push_back("--no-plots");
  if (!o.pace.empty()) world.insert(world.end(), {"--pace", o.pace});
  start("world", world, Role::kLead);
  std::vector<std::string> planner = {build + "/planner_node/planner_node", o.scenario};
  planner.insert(planner.end(), common.begin(), common.end());
  start("planner", planner, Role::kMember);
  for (int id : ids) {
    std::vector<std::string> robot = {build + "/robot_node/robot_node", o.scenario, "--id",
                                      std::to_string(id)};
    robot.insert(robot.end(), common.begin(), common.end());
    robot.insert(robot.end(), rt.begin(), rt.end());
    robot.insert(robot.end(), ex.begin(), ex.end());
    start("robot_" + std::to_string(id), robot, Role::kMember);
  }
  const std::string security = o.secure.empty() ? "" : " with DDS Security (" + o.secure + ")";
  std::string where;
  if (discovery != "mesh") where += ", discovery " + discovery;
  if (!o.netns.empty()) {
    where += ", over network namespaces " + o.netns + " (" + std::to_string(plan.per_host) +
             " robots each at most)";
  }
  if (o.only.empty()) {
    std::cout << "run_scenario: " << name << " on DDS domain " << domain << security << where
              << ": world, planner and " << ids.size() << " robots (logs: " << logs << ")"
              << std::endl;
  } else {
    std::cout << "run_scenario: " << name << " on DDS domain " << domain << security << ": "
              << Join(started, " ") << (started.empty() ? "" : " ") << "only (logs: " << logs << ")"
              << std::endl;
  }

  // --- The world decides the run (Supervise: every wait bounded).
  SupervisionParams params;
  params.timeout_s = static_cast<double>(*timeout);
  params.grace_s = grace_s;
  const SupervisionResult result = Supervise(team, params, cores, logs, std::cerr);
  fs::remove(t0);
  move_logs();
  if (result.cause == EndCause::kInterrupted) return result.exit_code;
  int rc = result.exit_code;
  std::cout << "run_scenario: " << Join(result.summary, " ") << std::endl;
  if (committed() && fs::exists(out + "/status.json")) {
    std::string status = ReadFile(out + "/status.json");
    std::erase_if(status, [](char c) { return c == '\n' || c == ' '; });
    std::cout << "run_scenario: " << status << " -> " << out << std::endl;
    // A run directory that is not complete is a failed run, whatever an exit code said.
    if (rc == 0 && !std::regex_search(ReadFile(out + "/status.json"),
                                      std::regex("\"status\": *\"complete\""))) {
      std::cerr << "run_scenario: the run is not complete: exit 1" << std::endl;
      rc = 1;
    }
  }
  // The first warnings and errors of the nodes' logs.
  std::vector<std::string> log_files;
  for (const auto& entry : fs::directory_iterator(logs)) {
    if (entry.path().extension() == ".log") log_files.push_back(entry.path().string());
  }
  std::sort(log_files.begin(), log_files.end());
  static const std::regex kWarning("\\] (warning|error):");
  int shown = 0;
  for (const std::string& f : log_files) {
    std::ifstream in(f);
    for (std::string line; shown < 20 && std::getline(in, line);) {
      if (std::regex_search(line, kWarning)) {
        std::cout << line << "\n";
        ++shown;
      }
    }
  }
  std::cout.flush();
  return rc;
}

}  // namespace formation::launch
