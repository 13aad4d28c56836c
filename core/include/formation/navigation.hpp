// Navigation layer: point-mass agents, formation control, swarming and
// obstacle avoidance (paper Section III, Eqs. 1-7, read as in
// docs/model.md). Every law is a plain function of (parameters, state).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "formation/centre_law.hpp"
#include "formation/obstacle.hpp"
#include "formation/types.hpp"

namespace formation {

// ---------------------------------------------------------------------------
// Parameters (constant over a run)
// ---------------------------------------------------------------------------

/// Point-mass agent of Eq. 1 (also the virtual centre of Eq. 4).
struct AgentParams {
  double mass_kg = 1.0;             ///< M [kg]
  double damping_Nspm = 1.0;        ///< B [N s/m]
  double extra_damping_Nspm = 9.0;  ///< k_d [N s/m], damping added by the controller
  double charge_C = 1.0;            ///< q [C], identical for every agent
  double max_speed_mps = 0.0;       ///< optional agent speed limit [m/s]; 0 = none (paper)
};

/// Formation control of Eqs. 2-3.
struct FormationParams {
  double alpha_m = 1.0;  ///< radius of the formation circle [m]
  double k_sk = 33.3;    ///< attraction gain [N/m^3]
  double k_r = 111.1;    ///< repulsion gain [N m^2/C^2]
};

/// Paper's scaling of the gains with alpha, as its numbers give it (not as
/// its sentence says): k_sk = 33.3 alpha, k_r = 111.1 alpha^2
/// (docs/model.md#gains-scaling-with-alpha).
inline double ScaledAttractionGain(double alpha_m) {
  return 33.3 * alpha_m;
}
inline double ScaledRepulsionGain(double alpha_m) {
  return 111.1 * alpha_m * alpha_m;
}

/// What an agent freezes when it first enters an obstacle's influence zone.
enum class EntryForce : std::uint8_t {
  kFormation = 0,  ///< f^FC at entry (paper Eq. 5)
  kDamping = 1,    ///< (B + k_d) p' at entry (docs/model.md#integrated-system-section-v)
};

/// Obstacle avoidance of Eqs. 5-7.
struct AvoidanceParams {
  double k_oa = 1.0;             ///< rotating-field gain k_OA [m^3] (not given by the paper)
  double tau_per_m = 0.05;       ///< tau: blending rate after leaving the zone, Eqs. 5 and 7 [1/m]
  double k_p = 3.3;              ///< k_p: centre correction gain, Eq. 7 [N/m]
  double min_distance_m = 0.02;  ///< r_k is clamped from below to keep the field finite [m]
  EntryForce entry_force = EntryForce::kFormation;
};

/// Code path of the peer sums of StepNavigationTeam (SIMD lanes, one agent
/// per lane). Every one gives the same bits (docs/model.md#one-result-on-every-instruction-set);
/// they differ only in speed.
enum class InstructionSet : std::uint8_t {
  kScalar = 0,  ///< portable C++, any CPU
  kSse2 = 1,    ///< x86-64
  kAvx2 = 2,    ///< x86-64 with AVX2
  kAvx512 = 3,  ///< x86-64 with AVX-512F (also runs the far-field option in lanes)
};

/// The fastest instruction set this CPU runs. Asks the CPU at every call and
/// keeps nothing: a program calls it once, at configuration.
InstructionSet BestInstructionSet();

/// Whether this CPU and build run `isa`.
bool IsAvailable(InstructionSet isa);

/// "scalar", "sse2", "avx2" or "avx512".
const char* InstructionSetName(InstructionSet isa);

/// One of the names above, or "best" (BestInstructionSet()); nullopt for an
/// unknown name or an instruction set this CPU lacks.
std::optional<InstructionSet> ParseInstructionSet(std::string_view name);

/// How the peer sum of Eq. 3 is evaluated inside a sample.
struct RepulsionEvaluation {
  /// 0 (default): exact, every peer at every RK4 stage. > 0: APPROXIMATION
  /// (off unless a scenario asks for it): peers farther than this from the
  /// agent's position at the start of the sample contribute their field
  /// linearised about that position (value and Jacobian computed once per
  /// sample); nearer peers stay exact. The error is second order in the
  /// agent's displacement over a sample (docs/benchmarks.md measures it).
  double far_field_m = 0.0;
  /// Code path of StepNavigationTeam's peer sums; not a scenario setting but
  /// the program's choice at configuration (formation_sim --simd). Same
  /// bits on every one. One this CPU lacks is replaced by the best it has.
  InstructionSet instruction_set = InstructionSet::kScalar;
};

/// Remedy for the centre-trapped end state (docs/model.md#remedy-centre-escape),
/// NOT the paper and off by default: an agent closer to the centre than
/// `radius_fraction` r*(N) is pushed away from it with a force that falls
/// linearly from `gain` k_sk r* (r*^2 - alpha^2) at the centre (the size of
/// each force on an agent of the polygon) to 0 at that radius, so the
/// polygon of radius r* is untouched. N is the exchange's team size.
struct CentreEscapeParams {
  double gain = 0.0;             ///< push at the centre over the polygon's force scale [-]; 0 = off
  double radius_fraction = 0.8;  ///< radius of the push over r*(N) [-], in (0, 1)
};

/// Barrier-certificate safety layer on the agent's acceleration
/// (docs/safety.md), NOT the paper and off by default: the acceleration of
/// Eq. 1 is replaced by the nearest one that keeps every pair of agents
/// 2 radius_m + margin_m apart and every agent radius_m + margin_m off every
/// obstacle (SafeAcceleration in formation/safety.hpp). StepNavigation
/// applies it; StepNavigationTeam then steps every agent with StepNavigation.
struct SafetyParams {
  bool barrier = false;      ///< the layer is on
  double gamma_per_s = 2.0;  ///< barrier rate gamma: h' >= -gamma h is kept [1/s]
  double margin_m = 0.25;    ///< clearance kept beyond the footprints [m]
  double radius_m = 0.5;     ///< footprint radius of every robot (Scenario::FootprintRadius) [m]
};

/// Everything the navigation layer of one robot needs; identical on every robot.
struct NavigationModel {
  AgentParams agent;
  FormationParams formation;
  CentreEscapeParams centre_escape;  ///< off unless a scenario asks for it
  AvoidanceParams avoidance;
  CentreLaw centre_law;
  std::vector<Obstacle> obstacles;  ///< at most kMaxObstacles
  double sample_time_s = 0.01;      ///< exchange period between agents [s]
  int substeps = 5;                 ///< RK4 substeps per sample time
  RepulsionEvaluation repulsion;    ///< exact unless a scenario asks otherwise
  SafetyParams safety;              ///< off unless a scenario asks for it
};

// ---------------------------------------------------------------------------
// State
// ---------------------------------------------------------------------------

/// Phase of one agent with respect to one obstacle
/// (docs/model.md#eq-5-obstacle-avoidance).
enum class ZonePhase : std::uint8_t {
  kNeverInside = 0,  ///< f = f^FC
  kInside = 1,       ///< rotating field around the frozen entry force
  kLeft = 2,         ///< blend from the frozen entry force back to f^FC
};

struct ObstacleContact {
  ZonePhase phase = ZonePhase::kNeverInside;
  Vec2 entry_force_N = Vec2::Zero();  ///< force frozen at first entry [N]
  double sigma = 1.0;                 ///< rotation sense: +1 counter-clockwise, -1 clockwise
};

/// On-board navigation state of one agent.
struct AgentState {
  Vec2 p_m = Vec2::Zero();                                ///< position [m]
  Vec2 v_mps = Vec2::Zero();                              ///< velocity [m/s]
  std::array<ObstacleContact, kMaxObstacles> contacts{};  ///< one per obstacle
};

/// What one agent publishes to its peers after every exchange.
struct PeerState {
  int robot_id = 0;
  Vec2 p_m = Vec2::Zero();
  Vec2 v_mps = Vec2::Zero();
};

// ---------------------------------------------------------------------------
// Laws
// ---------------------------------------------------------------------------

/// Eq. 3: electrostatic repulsion on an agent at p_m from every peer in
/// `team` except `self_id`. Sums run in the order of `team` (ascending id),
/// so every process obtains the same bits.
Vec2 RepulsionForce(const FormationParams& formation, double charge_C, int self_id, const Vec2& p_m,
                    std::span<const PeerState> team);

/// Eq. 2: attraction to the circle of radius alpha about the centre c_m.
Vec2 AttractionForce(const FormationParams& formation, const Vec2& p_m, const Vec2& c_m);

/// Eq. 2-3: f^FC = f^E + attraction.
Vec2 FormationForce(const FormationParams& formation, double charge_C, int self_id, const Vec2& p_m,
                    const Vec2& c_m, std::span<const PeerState> team);

/// Eq. 5: obstacle-avoidance force given f^FC and the agent's contact with
/// one obstacle. `r_m` is the clamped distance to the boundary, `normal` the
/// outward normal there.
Vec2 AvoidanceForce(const AvoidanceParams& avoidance, const Obstacle& obstacle,
                    const ObstacleContact& contact, double r_m, const Vec2& normal,
                    const Vec2& formation_force_N);

/// Geometric centre x_m and closest approach r_m of the team (Eq. 6), with
/// the influence width of the obstacle that attains r_m.
struct TeamObstacleSummary {
  Vec2 mean_position_m = Vec2::Zero();
  double min_distance_m = 0.0;  ///< +inf without obstacles
  double influence_m = 0.0;     ///< r_a of the nearest obstacle
};
TeamObstacleSummary SummariseTeam(const NavigationModel& model, std::span<const PeerState> team);

/// Eq. 7: force on the virtual centre, i.e. the planner's desired force plus
/// the correction that keeps the centre near the team while it goes around an
/// obstacle.
Vec2 CentreForce(const NavigationModel& model, const CentreState& centre,
                 const TeamObstacleSummary& summary);

/// Point-mass acceleration of Eq. 1: (f - (B + k_d) v) / M.
inline Vec2 PointMassAcceleration(const AgentParams& agent, const Vec2& force_N,
                                  const Vec2& v_mps) {
  return (force_N - (agent.damping_Nspm + agent.extra_damping_Nspm) * v_mps) / agent.mass_kg;
}

// ---------------------------------------------------------------------------
// Step
// ---------------------------------------------------------------------------

/// Advances one agent and its own copy of the virtual centre over one sample
/// time with `model.substeps` RK4 substeps. The plain scalar definition of
/// the step, written stage by stage after the paper's equations; it keeps
/// nothing between calls and allocates nothing.
///
/// Information flow (decentralised): `team` holds the states every active
/// agent (self included) published at the start of the step, sorted by
/// ascending robot id; they are held constant over the step. The centre
/// evolves from `team` alone, so every robot's copy is bit-identical. The
/// obstacle phases are updated at substep boundaries from the agent's own
/// position.
void StepNavigation(const NavigationModel& model, int self_id, std::span<const PeerState> team,
                    AgentState& agent, CentreState& centre);

/// What the safety layer (SafetyParams) did during one StepNavigation.
struct SafetyCounts {
  int stages_modified = 0;    ///< RK4 stages whose acceleration it changed
  int stages_infeasible = 0;  ///< RK4 stages it braked because its constraints contradicted
};

/// StepNavigation that also reports what the safety layer did (zeros when it is off).
void StepNavigation(const NavigationModel& model, int self_id, std::span<const PeerState> team,
                    AgentState& agent, CentreState& centre, SafetyCounts& safety);

/// One agent stepped by StepNavigationTeam.
struct AgentSlot {
  int robot_id = 0;
  AgentState* agent = nullptr;
  CentreState* centre = nullptr;
};

/// Buffers StepNavigationTeam reuses from sample to sample, owned by the
/// caller (no allocation once they have grown to the team size). What they
/// hold between calls is never state: a step overwrites it before reading
/// it, so a copy starts empty and any scratch gives the same bits.
class NavigationScratch {
 public:
  NavigationScratch();
  ~NavigationScratch();
  NavigationScratch(const NavigationScratch& other);  ///< empty buffers
  NavigationScratch& operator=(const NavigationScratch& other);
  NavigationScratch(NavigationScratch&& other) noexcept;
  NavigationScratch& operator=(NavigationScratch&& other) noexcept;

  struct Buffers;  ///< defined inside the core (the exchange in columns, near lists)
  Buffers& buffers();

 private:
  std::unique_ptr<Buffers> buffers_;
};

/// Someone who can run independent jobs at once. The core has no threads:
/// a program that has them (formation_sim) passes an implementation to the
/// team steps, which split the agents of a sample into jobs that write
/// disjoint agents, so the result is the same bits with or without it.
class ParallelJobs {
 public:
  virtual ~ParallelJobs() = default;
  /// Jobs that can run at once (>= 1).
  virtual int Concurrency() const = 0;
  /// Runs body(context, job) for job = 0 .. jobs-1, possibly concurrently,
  /// and returns when all have returned. Must not allocate.
  virtual void Run(int jobs, void (*body)(void* context, int job), void* context) = 0;
  /// Teams smaller than min_agents are stepped on the caller's thread (the
  /// hand-over costs more than it saves).
  static constexpr int kDefaultMinAgents = 256;
  int min_agents = kDefaultMinAgents;
};

/// StepNavigation for several agents of one team on the same exchange: the
/// fast stepper. The O(N) peer sums of groups of agents run in SIMD lanes
/// (one agent per lane, `model.repulsion.instruction_set`), and the team
/// summary is computed once; every agent gets exactly the bits
/// StepNavigation would give it (tests/unit/test_scalar_step.cpp checks every
/// state bit on every instruction set), so the single-process simulator and
/// one robot_node per robot agree.
void StepNavigationTeam(const NavigationModel& model, std::span<const PeerState> team,
                        std::span<const AgentSlot> agents, NavigationScratch& scratch,
                        ParallelJobs* parallel = nullptr);

/// Initial navigation state of an agent at rest at p_m.
AgentState MakeAgentState(const Vec2& p_m, const Vec2& v_mps = Vec2::Zero());

/// Equilibrium radius r* of a regular N-gon under the force balance
/// k_sk r (r^2 - alpha^2) = k_r q^2 / (4 r^2) sum csc(pi j/N)
/// (docs/model.md#equilibrium-radius-r). A 200-step bisection, computed
/// afresh at every call: a caller that needs it often keeps the value.
double EquilibriumRadius(const FormationParams& formation, double charge_C, int n_agents);

/// Radius of a regular ring of `ring_size` agents about the centre with
/// `centre_agents` (0 or 1) agents at the centre: the root r > alpha of
/// k_sk r^3 (r^2 - alpha^2) = k_r q^2 (1/4 sum_j csc(pi j / M) + centre_agents),
/// by the same bisection. With no agent at the centre this is EquilibriumRadius;
/// alpha when nothing pushes outwards (k_r = 0, one agent) or k_sk = 0.
double RingEquilibriumRadius(const FormationParams& formation, double charge_C, int ring_size,
                             int centre_agents);

/// Stiffness [N/m] with which the regular N-gon of radius r*(N) couples one
/// agent to its peers through Eq. 3: k_r q^2 sum_j 2 / d_j^3 over the peers
/// at d_j = 2 r* sin(pi j / N), the sum of the pair stiffnesses along the
/// lines joining them (docs/model.md#the-held-exchange). 0 for N < 2.
double ExchangeCouplingStiffness(const FormationParams& formation, double charge_C, int n_agents);

/// The held-exchange number K_c dt / (B + k_d) of a team of n_agents [-]:
/// the coupling stiffness above times the sample time over the damping.
/// The peers' positions are held over a sample, so the coupling acts with a
/// delay of up to one sample; a lightly damped mode of stiffness K grows
/// under that delay once K dt / (B + k_d) exceeds about 2, whatever
/// integrates the sample. A scale for the whole team, not a sharp boundary
/// (docs/model.md#the-held-exchange measures where teams stop settling).
double HeldExchangeNumber(const NavigationModel& model, int n_agents);

/// Largest held-exchange number the scenario loader accepts
/// (docs/model.md#the-held-exchange says where it comes from).
inline constexpr double kMaxHeldExchangeNumber = 20.0;

}  // namespace formation
