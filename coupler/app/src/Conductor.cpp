#include "armorflow/coupler/Conductor.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/coupling/CheckpointStore.hpp"
#include "armorflow/coupling/DurableFile.hpp"
#include "armorflow/coupling/LoadRamp.hpp"
#include "armorflow/coupling/PreflowMonitor.hpp"
#include "armorflow/coupling/ProcessGroup.hpp"
#include "armorflow/coupling/RunOutput.hpp"
#include "armorflow/coupling/TimeStepPlanner.hpp"
#include "armorflow/wire/MessageLimit.hpp"
#include "armorflow/wire/PeerLink.hpp"
#include "CouplerState.hpp"
#include "CouplerSecurity.hpp"

namespace armorflow::coupler {
namespace fs = std::filesystem;
using namespace armorflow::wire;
using coupling::RunSettings;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string resolveProgram(const std::string& prog, const std::string& exeDir) {
  if (prog.find('/') != std::string::npos) return prog;
  const fs::path beside = fs::path(exeDir) / prog;
  if (fs::exists(beside)) return beside.string();
  return prog;  // execvp searches PATH
}

std::string autoEndpoint(const std::string& runDir, const std::string& name) {
  std::string p = fs::absolute(fs::path(runDir) / (name + ".sock")).string();
  if (p.size() > 100)  // ipc paths are limited to 107 bytes by sockaddr_un
    p = "/tmp/armorflow-" + std::to_string(::getpid()) + "-" + name + ".sock";
  return "ipc://" + p;
}

// A carried member to its checkpoint field and back (Group::carriedFields): as they are, but
// the DEM's state, kept as its frames in the run, is arrays in the checkpoint.
template <class M, class F>
void carry(const M& from, F& to) {
  to = from;
}
void carry(const std::optional<ParticleFrames>& from, std::optional<ParticleData>& to) {
  to = from ? std::optional<ParticleData>(from->toData()) : std::nullopt;
}
void carry(const std::optional<ParticleData>& from, std::optional<ParticleFrames>& to) {
  to = from ? std::optional<ParticleFrames>(ParticleFrames::fromData(*from)) : std::nullopt;
}

// The largest frame accepted from a service (ZMQ_MAXMSGSIZE, fixed when the socket connects):
// coupling.max_message_bytes, or derived from the grid and an assumed particle count (the DEM
// reports its own only in SetupReply, and the hand-shake then compares). Launched services get
// the same limit through ARMORFLOW_MAX_MESSAGE_BYTES. Oversized frames are refused by ZeroMQ
// before they are allocated (wire/MessageLimit.hpp).
std::int64_t messageLimit(const RunSettings& s) {
  if (s.maxMessageBytes > 0) return s.maxMessageBytes;
  return frameLimit(s.grid.cellCount(), kAssumedParticles);
}

class Group {
 public:
  Group(const RunSettings& s, const config::Document& doc, const RunOptions& o)
      : s_(s), doc_(doc), o_(o), log_("coupler") {
    // Test hook (docs/checkpoint.md): the coupler kills itself (SIGKILL) at the start of this
    // coupling step, as a deterministic stand-in for a crash.
    if (const char* k = std::getenv("ARMORFLOW_TEST_KILL_AT_STEP"); k && *k)
      killAtStep_ = std::strtoull(k, nullptr, 10);
  }
  RunSummary run();

 private:
  void start();
  void handshake();
  void agreeTimeSteps();
  // The schedule (docs/checkpoint.md): a cursor over flow steps and their phases, advanced one
  // coupling step (or one phase change) at a time; checkpoints are taken between two calls.
  void runSchedule();
  void advanceSchedule();
  void enterPhase(Phase p);
  void checkpointIfDue();
  void writeCheckpoint();
  void restartServices(const coupling::LoadedCheckpoint& ck);
  CouplerState capture() const;
  void apply(const CouplerState& st);
  // The members a checkpoint carries one to one, each with its CouplerState field: capture()
  // and apply() walk this one list (G is Group or const Group, S the matching state).
  template <class G, class S, class F>
  static void carriedFields(G& g, S& c, F&& f);
  void writeRunningStatus() const;
  std::string lastCheckpointText() const;
  // One coupling step of `stage` to `target`: requests to the CFD and DEM per the scheme.
  // `nextTarget`: the end of the next coupling step when it is a two-way step of the same stage
  // (the parallel scheme may then send the next request of the solver that replied first early,
  // see step()). `lastOfStage`: the stage's last coupling step (a held stage then asks the DEM
  // for its state).
  void step(Stage stage, double target, double inlet, bool newStage,
            std::optional<double> nextTarget = std::nullopt, bool lastOfStage = true);
  bool mayPipeline(double target) const;
  // Whether the output / checkpoint interval ends at time t (s): one is written after the step.
  bool outputDue(double t) const { return s_.outputInterval > 0 && t + 1e-12 >= nextOutput_; }
  bool checkpointDue(double t) const {
    return s_.checkpointInterval > 0 && t + 1e-12 >= nextCheckpoint_;
  }
  void checkClock(const PeerLink& p, double reached, double target) const;
  void output(bool force);
  void progress(const char* stage, bool force);
  void shutdownPeers(const std::string& reason);
  PeerOptions peerOptions(const coupling::ServiceSettings& svc, Role role, std::size_t childIndex,
                          bool launched);

  const RunSettings& s_;
  const config::Document& doc_;
  const RunOptions& o_;
  Logger log_;
  zmq::context_t ctx_{1};
  coupling::ProcessGroup children_;
  CouplerSecurity security_;
  std::unique_ptr<PeerLink> dem_, cfd_;
  std::unique_ptr<coupling::RunOutput> out_;
  SetupReply demSetup_, cfdSetup_;
  coupling::TimeStepChoice ts_;
  double t_ = 0;
  std::uint64_t step_ = 0;
  std::optional<ParticleFrames> demState_;  // as the DEM sent it (forwarded to the CFD)
  std::optional<ForceData> forces_;
  AdvanceReply lastCfd_, lastDem_;
  double nextOutput_ = 0;
  std::uint64_t outputIndex_ = 0;
  Clock::time_point wallStart_ = Clock::now(), lastProgress_{};
  double demSeconds_ = 0, cfdSeconds_ = 0, demCompute_ = 0, cfdCompute_ = 0;
  // Exchange: wall time of the coupled requests beyond the critical path of the solvers' own
  // compute (a request to one solver: its wall minus its compute; both at once: the wall minus
  // the slower one's compute). Per step in stepExchange_ (the series), summed in exchange_.
  double exchange_ = 0, stepExchange_ = 0;
  // The parallel scheme's pipelined requests: the end time of the step each was sent for, and
  // the particle count of the DEM state the CFD's carried (its forces must match it).
  std::optional<double> demSentFor_, cfdSentFor_;
  std::size_t cfdSentParticles_ = 0;
  std::uint64_t demSentAhead_ = 0, cfdSentAhead_ = 0;  // how many (status.txt)
  Clock::time_point replyAt_[2];  // when the DEM's [0] and the CFD's [1] last parallel reply came
  double plannedEnd_ = 0;
  Stage stage_ = Stage::Unspecified;
  double inlet_ = 0;
  double lastStepDt_ = 0;  // s, the last coupling step's length (the pre-flow's is the CFD's own)
  // Schedule cursor and checkpoints.
  struct Cursor {
    std::size_t flowStep = 0;
    Phase phase = Phase::PreFlow;
    double phaseStart = 0;  // s
    long phaseSteps = 0;    // coupling steps done in this phase
  } cur_;
  std::optional<coupling::PreflowMonitor> monitor_;
  std::unique_ptr<coupling::CheckpointStore> store_;
  double nextCheckpoint_ = 0;
  std::optional<CouplerState> resumeFrom_;
  bool resendHeldBed_ = false;  // the first pre-flow step after a resume carries the particles
  std::optional<std::uint64_t> killAtStep_;  // test hook ARMORFLOW_TEST_KILL_AT_STEP
};

PeerOptions Group::peerOptions(const coupling::ServiceSettings& svc, Role role,
                               std::size_t childIndex, bool launched) {
  PeerOptions p;
  p.name = svc.name;
  p.endpoint = svc.endpoint;
  p.role = role;
  p.heartbeatTimeout = std::chrono::milliseconds(static_cast<long>(s_.heartbeatTimeout * 1000));
  p.connectTimeout = std::chrono::milliseconds(static_cast<long>(s_.startupTimeout * 1000));
  p.maxMessageBytes = messageLimit(s_);
  p.stop = o_.stop;
  if (launched) p.liveness = [this, childIndex] { return children_.deathOf(childIndex); };
  p.curve = security_.client(role);
  return p;
}

void Group::start() {
  fs::create_directories(fs::path(o_.runDir) / "logs");
  if (!resumeFrom_) {
    std::ofstream cfg(fs::path(o_.runDir) / "config.yaml");
    cfg << "# resolved configuration of this run (source: " << s_.file << ")\n" << doc_.dump();
  } else {
    // A resumed run keeps the interrupted run's service logs: logs/NAME.log -> logs/NAME.N.log.
    for (const auto* svc : {&s_.dem, &s_.cfd}) {
      const fs::path log = fs::path(o_.runDir) / "logs" / (svc->name + ".log");
      if (!fs::exists(log)) continue;
      int n = 1;
      while (fs::exists(fs::path(o_.runDir) / "logs" / (svc->name + "." + std::to_string(n) + ".log"))) ++n;
      fs::rename(log, fs::path(o_.runDir) / "logs" / (svc->name + "." + std::to_string(n) + ".log"));
    }
  }
  security_ = prepareSecurity(s_, o_.runDir, log_);  // before any launch (docs/security.md)
  auto prepare = [&](coupling::ServiceSettings svc, Role role) {
    if (svc.endpoint == "auto") svc.endpoint = autoEndpoint(o_.runDir, role == Role::Dem ? "dem" : "cfd");
    std::size_t index = 0;
    if (svc.launch) {
      std::vector<std::string> argv = svc.command;
      argv[0] = resolveProgram(argv[0], o_.executableDir);
      argv.push_back("--listen");
      argv.push_back(svc.endpoint);
      const std::string logFile = (fs::path(o_.runDir) / "logs" / (svc.name + ".log")).string();
      ::setenv("ARMORFLOW_MAX_MESSAGE_BYTES", std::to_string(messageLimit(s_)).c_str(), 1);
      security_.prepareChild(role);
      index = children_.launch(svc.name, argv, logFile);
      log_.info("launched " + svc.name + " (pid " + std::to_string(children_.child(index).pid) +
                ") on " + svc.endpoint + ", log " + logFile);
    } else {
      log_.info("connecting to " + svc.name + " at " + svc.endpoint);
    }
    return std::make_unique<PeerLink>(ctx_, peerOptions(svc, role, index, svc.launch));
  };
  dem_ = prepare(s_.dem, Role::Dem);
  cfd_ = prepare(s_.cfd, Role::Cfd);
  if (resumeFrom_)
    out_ = std::make_unique<coupling::RunOutput>(o_.runDir, s_.grid, resumeFrom_->output);
  else
    out_ = std::make_unique<coupling::RunOutput>(o_.runDir, s_.name, s_.grid, doc_.dump());
  const fs::path ckDir = fs::path(o_.runDir) / "checkpoints";
  if (!resumeFrom_ && fs::exists(ckDir)) {
    // A new run in this directory: an earlier run's checkpoints would not match its results.h5.
    log_.warning("removing the checkpoints of an earlier run in " + ckDir.string());
    fs::remove_all(ckDir);
  }
  if (s_.checkpointInterval > 0 || resumeFrom_) {
    store_ = std::make_unique<coupling::CheckpointStore>(ckDir.string(),
                                                         static_cast<std::size_t>(s_.checkpointKeep));
    if (resumeFrom_) store_->dropAfter(resumeFrom_->step);
  }
}

void Group::handshake() {
  Hello h{"armorflow", "0.1.0", Role::Dem};
  dem_->send(h, 0, s_.startTime);
  h.expectedRole = Role::Cfd;
  cfd_->send(h, 0, s_.startTime);
  auto replies = awaitAll({dem_.get(), cfd_.get()});
  const Role expected[2] = {Role::Dem, Role::Cfd};
  PeerLink* peers[2] = {dem_.get(), cfd_.get()};
  for (int i = 0; i < 2; ++i) {
    auto* r = std::get_if<HelloReply>(&replies[static_cast<std::size_t>(i)].body);
    if (!r)
      throw peerError("protocol order violated by " + peers[i]->name() + ": expected HelloReply, received " +
                      kindName(replies[static_cast<std::size_t>(i)].body));
    if (r->role != expected[i])
      throw peerError(peers[i]->name() + " at " + peers[i]->options().endpoint + " is a " +
                      roleName(r->role) + " solver, expected a " + roleName(expected[i]) + " solver");
    std::string caps;
    for (const auto& c : r->capabilities) caps += (caps.empty() ? "" : ", ") + c;
    log_.info(peers[i]->name() + ": " + r->solverName + " " + r->solverVersion + " [" + caps + "]");
  }
  RunSetup setup;
  setup.grid = s_.grid;
  setup.startTime = s_.startTime;
  setup.endTime = s_.plannedEndTime();
  setup.maxInletVelocity = s_.maxInletVelocity();
  setup.forceConfigYaml = s_.forceYaml;
  setup.gravity = s_.gravity;
  setup.fluidDensity = s_.fluidDensity;
  setup.fluidViscosity = s_.fluidViscosity;
  setup.runId = s_.name;
  setup.heartbeatInterval = s_.heartbeatInterval;
  setup.solverConfigYaml = s_.demYaml;
  dem_->send(setup, 0, s_.startTime);
  setup.solverConfigYaml = s_.cfdYaml;
  cfd_->send(setup, 0, s_.startTime);
  replies = awaitAll({dem_.get(), cfd_.get()});
  for (int i = 0; i < 2; ++i) {
    auto* r = std::get_if<SetupReply>(&replies[static_cast<std::size_t>(i)].body);
    if (!r)
      throw peerError("protocol order violated by " + peers[i]->name() + ": expected SetupReply, received " +
                      kindName(replies[static_cast<std::size_t>(i)].body));
    (i == 0 ? demSetup_ : cfdSetup_) = *r;
  }
  dem_->setGrid(s_.grid);
  // The DEM's state is only forwarded (to the CFD): checked, but kept in its frames.
  dem_->channel().setKeepParticleFrames(true);
  cfd_->setGrid(s_.grid);
  if (demSetup_.particleCount == 0) log_.warning("the DEM reports no particles");
  const std::uint64_t frameNeed = expectedFrameBytes(s_.grid.cellCount(), demSetup_.particleCount);
  if (frameNeed > static_cast<std::uint64_t>(messageLimit(s_)))
    throw configError(fmt() << s_.file << ": the DEM reports " << demSetup_.particleCount
                            << " particles; with " << s_.grid.cellCount()
                            << " cells frames of up to " << frameNeed
                            << " bytes are expected, above the limit of " << messageLimit(s_)
                            << " bytes: set coupling.max_message_bytes to at least "
                            << frameLimit(s_.grid.cellCount(), demSetup_.particleCount));
  log_.info(fmt() << "DEM: " << demSetup_.particleCount << " particles, stable step "
                  << demSetup_.stableTimeStep << " s; CFD: " << s_.grid.cellCount()
                  << " cells, stable step " << cfdSetup_.stableTimeStep << " s, "
                  << cfdSetup_.probeNames.size() << " probes");
  out_->setProbes(cfdSetup_.probeNames, cfdSetup_.probePositions);
}

void Group::agreeTimeSteps() {
  double tau = 0;
  if (demSetup_.particleCount > 0 && demSetup_.minParticleDiameter > 0)
    tau = coupling::particleRelaxationTime(demSetup_.minParticleDiameter,
                                           demSetup_.minParticleDensity, s_.fluidDensity,
                                           s_.fluidViscosity, s_.maxInletVelocity());
  ts_ = coupling::chooseTimeSteps(demSetup_.stableTimeStep, cfdSetup_.stableTimeStep, tau, s_.rules);
  log_.info(ts_.explanation);
  TimeStep msg{ts_.demTimeStep, ts_.cfdTimeStep, ts_.interval,
               static_cast<std::uint32_t>(ts_.substeps)};
  dem_->send(msg, 0, t_);
  cfd_->send(msg, 0, t_);
  const auto acks = awaitAll({dem_.get(), cfd_.get()});
  for (std::size_t i = 0; i < acks.size(); ++i)
    if (!std::holds_alternative<Ack>(acks[i].body))
      throw peerError(std::string("protocol order violated by ") + (i == 0 ? "dem_service" : "cfd_service") +
                      ": expected Ack, received " + kindName(acks[i].body));
}

void Group::checkClock(const PeerLink& p, double reached, double target) const {
  if (std::fabs(reached - target) > 1e-9 * std::max(1.0, std::fabs(target)))
    throw peerError(fmt() << "clock mismatch in coupling step " << step_ << ": " << p.name()
                          << " reached t = " << reached << " s, expected " << target
                          << " s (both solvers must end each step at the same time)");
}

// The parallel scheme can send the next two-way request of the solver that replied first as soon
// as its data are in, before the other's reply: the DEM's step n+1 takes the CFD's forces of step
// n, the CFD's step n+1 the DEM's state of step n. The solver then finds its request waiting and
// goes on without a round trip through the coupler, and the data flow is unchanged. Only when
// nothing else must reach the services between the two steps: no output, no checkpoint, no test
// kill, no stop request.
bool Group::mayPipeline(double target) const {
  if (s_.scheme != "parallel") return false;
  if (outputDue(target) || checkpointDue(target)) return false;
  if (killAtStep_ && step_ + 1 == *killAtStep_) return false;
  return !(o_.stop && o_.stop->load());
}

void Group::step(Stage stage, double target, double inlet, bool newStage,
                 std::optional<double> nextTarget, bool lastOfStage) {
  if (killAtStep_ && step_ + 1 == *killAtStep_) ::raise(SIGKILL);  // test hook
  stage_ = stage;
  inlet_ = inlet;
  lastStepDt_ = target - t_;
  ++step_;
  Advance toCfd{stage,        target,       inlet,        newStage,     std::nullopt,
                std::nullopt, std::nullopt, std::nullopt, std::nullopt, std::nullopt};
  Advance toDem{stage,        target,       inlet,        newStage,     std::nullopt,
                std::nullopt, std::nullopt, std::nullopt, std::nullopt, std::nullopt};
  // The load ramp: the DEM applies this fraction of the frozen flow's loads in this step (the
  // value at the step's end, so the step that ends the ramp applies the full loads).
  if (stage == Stage::OneWay && s_.oneWayRamp > 0)
    toDem.loadFactor = coupling::halfCosineRamp(target - cur_.phaseStart, s_.oneWayRamp);
  // In the held stages nobody uses the DEM's state (porosity and particles) before the next
  // stage sends it to the CFD: only their last step asks for it. A reply without it makes the
  // state of an earlier step void (demReply), so a checkpoint never carries a stale one.
  const bool held = stage == Stage::OneWay || stage == Stage::Settle;
  if (held && !lastOfStage) toDem.wantState = false;
  const bool coupled = stage == Stage::TwoWay;
  // This step's requests may have gone out during the last step (mayPipeline).
  const auto sentAhead = [&](std::optional<double>& sentFor, const char* who) {
    const bool sent =
        sentFor && std::fabs(*sentFor - target) <= 1e-12 * std::max(1.0, std::fabs(target));
    if (sentFor && !sent)
      throw Error(ExitCode::Internal, fmt() << "the " << who
                                            << "'s request sent ahead was for t = " << *sentFor
                                            << " s, the step ends at t = " << target << " s");
    sentFor.reset();
    return sent;
  };
  const bool demSent = sentAhead(demSentFor_, "DEM");
  const bool cfdSent = sentAhead(cfdSentFor_, "CFD");
  // The DEM's state goes to the CFD by move (no copy of the arrays); the DEM's reply refreshes it.
  const std::size_t demParticles = cfdSent ? cfdSentParticles_ : demState_ ? demState_->size() : 0;
  if (cfdSent) {
    // The CFD's request left with the DEM's state during the last step.
  } else if (coupled || (stage == Stage::PreFlow && newStage)) {
    if (!demState_) throw Error(ExitCode::Internal, "no DEM state to send to the CFD");
    toCfd.particleFrames = std::move(*demState_);
    demState_.reset();
  } else if (stage == Stage::PreFlow && resendHeldBed_ && demState_) {
    // Resumed within a pre-flow: the CFD's held bed is not in its checkpoint, so it gets the
    // particles again (the frames shared: the DEM returns no state during the pre-flow).
    toCfd.particleFrames = *demState_;
  }
  resendHeldBed_ = false;

  auto demReply = [&](Message m) {
    auto* r = std::get_if<AdvanceReply>(&m.body);
    if (!r) throw peerError("protocol order violated by dem_service: expected AdvanceReply, received " + std::string(kindName(m.body)));
    checkClock(*dem_, r->reachedTime, target);
    if (r->particleFrames) {
      if (r->particleFrames->cellCount() != s_.grid.cellCount())
        throw peerError(fmt() << "dem_service sent porosity for " << r->particleFrames->cellCount()
                              << " cells, the grid has " << s_.grid.cellCount());
      demState_ = std::move(r->particleFrames);
      r->particleFrames.reset();
    } else if (held) {
      demState_.reset();  // the DEM moved: the state before is not the DEM's any more
    }
    demCompute_ += r->computeSeconds;
    lastDem_ = std::move(*r);
  };
  auto cfdReply = [&](Message m) {
    auto* r = std::get_if<AdvanceReply>(&m.body);
    if (!r) throw peerError("protocol order violated by cfd_service: expected AdvanceReply, received " + std::string(kindName(m.body)));
    checkClock(*cfd_, r->reachedTime, target);
    if (coupled) {
      if (!r->forces) throw peerError("cfd_service sent no particle forces in a two-way step");
      if (r->forces->size() != demParticles)
        throw peerError(fmt() << "cfd_service sent forces for " << r->forces->size()
                              << " particles, the DEM has " << demParticles);
      forces_ = std::move(r->forces);
    }
    cfdCompute_ += r->computeSeconds;
    lastCfd_ = std::move(*r);
  };

  // The parallel scheme's first two-way step of a stage is staggered: there are no forces of a
  // previous step yet (enterPhase clears them at a two-way stage's start).
  const bool parallelScheme = s_.scheme == "parallel";
  const bool parallel = parallelScheme && !(coupled && !forces_ && !demSent);
  if (cfdSent && !parallel)
    throw Error(ExitCode::Internal,
                "the CFD's request went ahead into a step that is not parallel");
  if (coupled && !parallel) {
    // Staggered: the CFD advances with the DEM's latest porosity and returns the forces on the
    // particles; then the DEM advances under those forces.
    auto t0 = Clock::now();
    cfd_->send(std::move(toCfd), step_, t_);
    cfdReply(awaitAll({cfd_.get()})[0]);
    const double dtCfd = since(t0);
    cfdSeconds_ += dtCfd;
    if (parallelScheme) {
      toDem.forces = *forces_;  // a copy: the next (parallel) step's DEM gets these forces too
    } else {
      toDem.forces = std::move(*forces_);
      forces_.reset();
    }
    t0 = Clock::now();
    dem_->send(std::move(toDem), step_, t_);
    demReply(awaitAll({dem_.get()})[0]);
    const double dtDem = since(t0);
    demSeconds_ += dtDem;
    stepExchange_ = std::max(0.0, dtCfd - lastCfd_.computeSeconds) +
                    std::max(0.0, dtDem - lastDem_.computeSeconds);
  } else {
    if (coupled && !demSent) {  // parallel: forces of the previous step
      toDem.forces = std::move(*forces_);
      forces_.reset();
    }
    if (stage == Stage::OneWay && newStage) {
      // The frozen flow comes from the CFD's reply to the first one-way request.
      const auto t0 = Clock::now();
      cfd_->send(toCfd, step_, t_);
      cfdReply(awaitAll({cfd_.get()})[0]);
      const double dtCfd = since(t0);
      cfdSeconds_ += dtCfd;
      if (!lastCfd_.flow) throw peerError("cfd_service sent no flow field for the one-way stage");
      toDem.flow = std::move(lastCfd_.flow);
      const auto t1 = Clock::now();
      dem_->send(toDem, step_, t_);
      demReply(awaitAll({dem_.get()})[0]);
      const double dtDem = since(t1);
      demSeconds_ += dtDem;
      stepExchange_ = std::max(0.0, dtCfd - lastCfd_.computeSeconds) +
                      std::max(0.0, dtDem - lastDem_.computeSeconds);
    } else {
      // The DEM's request first: it is the small one (forces; the CFD's carries the porosity),
      // so the DEM starts computing without waiting for the encoding of the other.
      const auto t0 = Clock::now();
      if (!demSent) dem_->send(toDem, step_, t_);
      if (!cfdSent) cfd_->send(toCfd, step_, t_);
      // Whichever solver replies first gets its next request at once: the DEM with the CFD's
      // forces of this step, or the CFD with the DEM's state of this step.
      bool demDone = false, cfdDone = false;
      // A request that went ahead started computing when the solver's previous reply left, that
      // is about when it arrived here: that head start is no part of this step's critical path.
      const double headDem = demSent ? seconds(t0 - replyAt_[0]) : 0.0;
      const double headCfd = cfdSent ? seconds(t0 - replyAt_[1]) : 0.0;
      auto r =
          awaitAll({dem_.get(), cfd_.get()}, [&](std::size_t i, Message& m, std::size_t pending) {
            replyAt_[i] = Clock::now();
            if (pending == 0 || !coupled || !nextTarget) return;
            Advance next{Stage::TwoWay, *nextTarget,  inlet,        false,        std::nullopt,
                         std::nullopt,  std::nullopt, std::nullopt, std::nullopt, std::nullopt};
            if (i == 1) {
              cfdReply(std::move(m));
              cfdDone = true;
              if (!forces_ || !mayPipeline(target)) return;
              next.forces = std::move(*forces_);
              forces_.reset();
              dem_->send(std::move(next), step_ + 1, target);
              demSentFor_ = *nextTarget;
              ++demSentAhead_;
            } else {
              demReply(std::move(m));
              demDone = true;
              if (!demState_ || !mayPipeline(target)) return;
              cfdSentParticles_ = demState_->size();
              next.particleFrames = std::move(*demState_);
              demState_.reset();
              cfd_->send(std::move(next), step_ + 1, target);
              cfdSentFor_ = *nextTarget;
              ++cfdSentAhead_;
            }
          });
      if (!demDone) demReply(std::move(r[0]));
      if (!cfdDone) cfdReply(std::move(r[1]));
      const double dt = since(t0);
      // Concurrent: attribute the wall time by the solvers' own compute shares.
      const double a = lastDem_.computeSeconds, b = lastCfd_.computeSeconds;
      demSeconds_ += a + b > 0 ? dt * a / (a + b) : dt / 2;
      cfdSeconds_ += a + b > 0 ? dt * b / (a + b) : dt / 2;
      stepExchange_ =
          std::max(0.0, dt - std::max(std::max(0.0, a - headDem), std::max(0.0, b - headCfd)));
    }
  }
  exchange_ += stepExchange_;
  t_ = target;
  coupling::StepRecord rec;
  rec.time = t_;
  rec.step = step_;
  rec.stage = static_cast<int>(stage);
  rec.inletVelocity = inlet;
  rec.demKineticEnergy = lastDem_.kineticEnergy;
  rec.cfdResidual = lastCfd_.residual;
  if (lastCfd_.momentumResidual) rec.cfdMomentumResidual = *lastCfd_.momentumResidual;
  rec.cfdIterations = lastCfd_.iterations;
  rec.cfdMaxVelocity = lastCfd_.maxVelocity;
  rec.wallTime = since(wallStart_);
  rec.demComputeWallTime = lastDem_.computeSeconds;
  rec.cfdComputeWallTime = lastCfd_.computeSeconds;
  rec.exchangeWallTime = stepExchange_;
  // The probe row goes with the step's row: a step that fails half-way adds neither.
  if (lastCfd_.probes)
    out_->addProbeSample(t_, lastCfd_.probes->velocity, lastCfd_.probes->pressure,
                         lastCfd_.probes->k);
  out_->addStep(rec);
  output(false);
  progress(stageName(stage), false);
}

void Group::output(bool force) {
  if (!force && !outputDue(t_)) return;
  std::vector<NamedArray> demArrays, cfdArrays;
  if (s_.outputParticles) {
    dem_->send(OutputRequest{outputIndex_}, step_, t_);
    demArrays = dem_->await<OutputReply>("OutputReply").arrays;
  }
  if (s_.outputFields) {
    cfd_->send(OutputRequest{outputIndex_}, step_, t_);
    cfdArrays = cfd_->await<OutputReply>("OutputReply").arrays;
  }
  out_->writeSnapshot(t_, step_, static_cast<int>(stage_), demArrays, cfdArrays);
  ++outputIndex_;
  while (nextOutput_ <= t_ + 1e-12) nextOutput_ += std::max(s_.outputInterval, 1e-12);
  writeRunningStatus();
}

void Group::progress(const char* stage, bool force) {
  const double wall = since(wallStart_);
  if (!force && std::chrono::duration<double>(Clock::now() - lastProgress_).count() < s_.progressInterval)
    return;
  lastProgress_ = Clock::now();
  const double total = plannedEnd_ - s_.startTime;
  const double frac = total > 0 ? std::min(1.0, (t_ - s_.startTime) / total) : 1.0;
  const double eta = frac > 0 ? wall * (1 - frac) / frac : 0.0;
  char line[400];
  std::snprintf(line, sizeof line,
                "[%-8s] t = %9.4f / %.4f s  step %6llu  dt_cfd %.3e s  dt_dem %.3e s x %ld  "
                "U_in %.3f m/s  wall %8.1f s  ETA %8.1f s (upper bound)",
                stage, t_, plannedEnd_, static_cast<unsigned long long>(step_),
                lastStepDt_ > 0 ? lastStepDt_ : ts_.cfdTimeStep, ts_.demTimeStep, ts_.substeps, inlet_, wall, eta);
  std::cout << line << std::endl;
}

void Group::enterPhase(Phase p) {
  cur_.phase = p;
  cur_.phaseStart = t_;
  cur_.phaseSteps = 0;
  if (p == Phase::TwoWay) forces_.reset();
}

void Group::runSchedule() {
  while (cur_.flowStep < s_.steps.size()) {
    checkpointIfDue();
    advanceSchedule();
  }
}

// Each flow step: pre-flow (until developed), one-way (optional), two-way for the step's
// duration, settle; then an output. One call does one coupling step, or changes the phase when
// the current one is over or switched off; the cursor always names what comes next.
void Group::advanceSchedule() {
  const auto& fstep = s_.steps[cur_.flowStep];
  const auto stepsFor = [&](double duration) {
    return static_cast<long>(std::llround(duration / ts_.interval));
  };
  const auto target = [&](long i) { return cur_.phaseStart + static_cast<double>(i) * ts_.interval; };
  // Runs coupling step i of an n-step phase, then moves on to `next` after the last one.
  const auto stepOf = [&](Stage stage, long n, double inlet, Phase next) {
    if (cur_.phaseSteps >= n) return enterPhase(next);
    const long i = cur_.phaseSteps + 1;
    step(stage, target(i), inlet, i == 1,
         stage == Stage::TwoWay && i < n ? std::optional<double>(target(i + 1)) : std::nullopt,
         i >= n);
    cur_.phaseSteps = i;
    if (i >= n) enterPhase(next);
  };
  switch (cur_.phase) {
    case Phase::PreFlow: {
      if (cur_.phaseSteps == 0 && !monitor_)
        log_.info(fmt() << "flow step " << cur_.flowStep + 1 << " of " << s_.steps.size() << ": "
                        << fstep.velocity << " m/s for " << fstep.duration << " s");
      if (!(s_.preflow.enabled && s_.preflow.maxTime > 0)) return enterPhase(Phase::OneWay);
      if (!monitor_) monitor_.emplace(s_.preflow, cur_.phaseStart);
      // The DEM is held, so the pre-flow may use the CFD's own (larger) stable step, and one
      // request may span several of them (the CFD sub-steps; one exchange per request).
      double dt = std::max(ts_.interval, std::min(lastCfd_.stableTimeStep > 0 ? lastCfd_.stableTimeStep
                                                                           : cfdSetup_.stableTimeStep,
                                                 cfdSetup_.stableTimeStep));
      dt *= static_cast<double>(s_.preflow.stepsPerRequest);
      dt = std::min(dt, cur_.phaseStart + s_.preflow.maxTime - t_);
      bool developed = dt <= 1e-12;
      if (!developed) {
        step(Stage::PreFlow, t_ + dt, fstep.velocity, cur_.phaseSteps == 0);
        ++cur_.phaseSteps;
        developed = monitor_->update(t_, lastCfd_.residual,
                                     lastCfd_.probes ? lastCfd_.probes->velocity : std::vector<Vec3>{});
      }
      if (developed) {
        log_.info("pre-flow: " + monitor_->reason());
        monitor_.reset();
        enterPhase(Phase::OneWay);
      }
      return;
    }
    case Phase::OneWay:
      if (!(s_.oneWay && s_.oneWayDuration > 0)) return enterPhase(Phase::TwoWay);
      if (cur_.phaseSteps == 0 && s_.oneWayRamp > 0)
        log_.info(fmt() << "one-way: the fluid loads on the DEM rise from 0 to full over "
                        << s_.oneWayRamp << " s (half-cosine ramp) of the " << s_.oneWayDuration
                        << " s stage");
      return stepOf(Stage::OneWay, std::max(1L, stepsFor(s_.oneWayDuration)), fstep.velocity, Phase::TwoWay);
    case Phase::TwoWay:
      return stepOf(Stage::TwoWay, stepsFor(fstep.duration), fstep.velocity, Phase::Settle);
    case Phase::Settle:
      if (!(s_.settleDuration > 0)) return enterPhase(Phase::End);
      return stepOf(Stage::Settle, std::max(1L, stepsFor(s_.settleDuration)), 0.0, Phase::End);
    case Phase::End:
      output(true);
      ++cur_.flowStep;
      enterPhase(Phase::PreFlow);
      return;
  }
}

void Group::checkpointIfDue() {
  if (!checkpointDue(t_)) return;
  while (nextCheckpoint_ <= t_ + 1e-12) nextCheckpoint_ += s_.checkpointInterval;
  writeCheckpoint();
}

// A coupled checkpoint between two coupling steps: the output up to now goes to disk first,
// then each service's state, then the coupler's; the store names the checkpoint in its manifest
// only when every part is on disk.
void Group::writeCheckpoint() {
  const auto t0 = Clock::now();
  out_->flush();
  const std::string tag = fmt() << "step-" << step_;
  dem_->send(CheckpointRequest{tag}, step_, t_);
  cfd_->send(CheckpointRequest{tag}, step_, t_);
  auto replies = awaitAll({dem_.get(), cfd_.get()});
  std::vector<std::pair<std::string, std::string>> parts;
  parts.emplace_back("coupler", capture().serialize());
  PeerLink* peers[2] = {dem_.get(), cfd_.get()};
  for (std::size_t i = 0; i < 2; ++i) {
    auto* r = std::get_if<CheckpointReply>(&replies[i].body);
    if (!r)
      throw peerError("protocol order violated by " + peers[i]->name() +
                      ": expected CheckpointReply, received " + kindName(replies[i].body));
    if (r->tag != tag)
      throw peerError(peers[i]->name() + " answered CheckpointRequest '" + tag + "' with tag '" + r->tag + "'");
    parts.emplace_back(peers[i]->name(), std::string(r->state.begin(), r->state.end()));
  }
  std::size_t bytes = 0;
  for (const auto& p : parts) bytes += p.second.size();
  const auto e = store_->write(step_, t_, phaseName(cur_.phase), parts);
  log_.info(fmt() << "checkpoint " << e.id << " at t = " << t_ << " s: " << bytes << " bytes in "
                  << since(t0) << " s");
}

void Group::restartServices(const coupling::LoadedCheckpoint& ck) {
  PeerLink* peers[2] = {dem_.get(), cfd_.get()};
  for (PeerLink* p : peers) {
    const auto it = ck.parts.find(p->name());
    if (it == ck.parts.end())
      throw ioError("checkpoint " + ck.entry.id + " has no part for " + p->name());
    p->send(RestartRequest{ck.entry.id, std::vector<std::uint8_t>(it->second.begin(), it->second.end())},
            0, ck.entry.time);
  }
  const auto acks = awaitAll({dem_.get(), cfd_.get()});
  for (std::size_t i = 0; i < acks.size(); ++i)
    if (!std::holds_alternative<Ack>(acks[i].body))
      throw peerError("protocol order violated by " + peers[i]->name() +
                      ": expected Ack to RestartRequest, received " + kindName(acks[i].body));
}

template <class G, class S, class F>
void Group::carriedFields(G& g, S& c, F&& f) {
  f(g.t_, c.time);
  f(g.step_, c.step);
  f(g.nextOutput_, c.nextOutput);
  f(g.nextCheckpoint_, c.nextCheckpoint);
  f(g.outputIndex_, c.outputIndex);
  f(g.lastCfd_.stableTimeStep, c.cfdStableTimeStep);
  f(g.lastCfd_.residual, c.cfdResidual);
  f(g.lastCfd_.maxVelocity, c.cfdMaxVelocity);
  f(g.lastCfd_.iterations, c.cfdIterations);
  f(g.lastDem_.stableTimeStep, c.demStableTimeStep);
  f(g.lastDem_.kineticEnergy, c.demKineticEnergy);
  f(g.stage_, c.stage);
  f(g.inlet_, c.inlet);
  f(g.demSeconds_, c.demSeconds);
  f(g.cfdSeconds_, c.cfdSeconds);
  f(g.demCompute_, c.demCompute);
  f(g.cfdCompute_, c.cfdCompute);
  f(g.exchange_, c.exchangeSeconds);
  f(g.demSentAhead_, c.demRequestsSentAhead);
  f(g.cfdSentAhead_, c.cfdRequestsSentAhead);
  f(g.demState_, c.demState);
  f(g.forces_, c.forces);
}

CouplerState Group::capture() const {
  CouplerState c;
  c.configCrc = coupling::crc32Of(doc_.dump());
  c.demTimeStep = ts_.demTimeStep;
  c.cfdTimeStep = ts_.cfdTimeStep;
  c.interval = ts_.interval;
  c.substeps = ts_.substeps;
  carriedFields(*this, c, [](const auto& member, auto& field) { carry(member, field); });
  c.flowStep = cur_.flowStep;
  c.phase = cur_.phase;
  c.phaseStart = cur_.phaseStart;
  c.phaseSteps = cur_.phaseSteps;
  if (monitor_) c.monitor = monitor_->state();
  c.wallSeconds = since(wallStart_);
  c.output = out_->position();
  return c;
}

void Group::apply(const CouplerState& c) {
  if (c.demTimeStep != ts_.demTimeStep || c.cfdTimeStep != ts_.cfdTimeStep ||
      c.interval != ts_.interval || c.substeps != ts_.substeps)
    throw Error(ExitCode::Config,
                fmt() << "cannot resume: the services agreed other time steps than the checkpoint's "
                      << "(DEM " << ts_.demTimeStep << " s, interval " << ts_.interval << " s x "
                      << ts_.substeps << "; checkpoint: DEM " << c.demTimeStep << " s, interval "
                      << c.interval << " s x " << c.substeps << "): the services differ from the "
                      << "interrupted run's");
  carriedFields(*this, c, [](auto& member, const auto& field) { carry(field, member); });
  cur_ = {static_cast<std::size_t>(c.flowStep), c.phase, c.phaseStart, static_cast<long>(c.phaseSteps)};
  if (c.monitor) monitor_.emplace(s_.preflow, *c.monitor);
  wallStart_ = Clock::now() - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(c.wallSeconds));
}

std::string Group::lastCheckpointText() const {
  if (!store_ || store_->entries().empty()) return "no checkpoint was written";
  const auto& e = store_->entries().back();
  return fmt() << "the last complete checkpoint is " << e.id << " at t = " << e.time
               << " s: 'armorflow resume " << o_.runDir << "' continues from it";
}

// status.txt while the run is going: what is on disk, after every output interval (replaced
// atomically, so it never names more than results.h5 holds).
void Group::writeRunningStatus() const {
  const auto pos = out_->position();
  std::ostringstream st;
  st << "state: running\ncoupling_steps: " << step_ << "\nsimulated_seconds: " << t_ - s_.startTime
     << "\ndem_requests_sent_ahead: " << demSentAhead_
     << "\ncfd_requests_sent_ahead: " << cfdSentAhead_ << "\noutput_snapshots: " << pos.snapshots
     << "\nseries_rows: " << pos.seriesRows << "\nlast_checkpoint: "
     << (store_ && !store_->entries().empty() ? store_->entries().back().id : std::string("none"))
     << "\n";
  coupling::writeFileDurably((fs::path(o_.runDir) / "status.txt").string(), st.str());
}

void Group::shutdownPeers(const std::string& reason) {
  for (PeerLink* p : {dem_.get(), cfd_.get()}) {
    if (!p) continue;
    try {
      p->send(Shutdown{reason}, step_, t_);
    } catch (...) {
    }
  }
  // Wait briefly for the acknowledgements (a dead peer just times out).
  const auto end = Clock::now() + std::chrono::milliseconds(1500);
  bool demDone = !dem_, cfdDone = !cfd_;
  while ((!demDone || !cfdDone) && Clock::now() < end) {
    for (auto* pair : {&demDone, &cfdDone}) {
      PeerLink* p = pair == &demDone ? dem_.get() : cfd_.get();
      if (*pair) continue;
      try {
        auto m = p->channel().receive(std::chrono::milliseconds(20));
        if (m && std::holds_alternative<Ack>(m->body)) *pair = true;
      } catch (...) {
        *pair = true;
      }
    }
  }
}

RunSummary Group::run() {
  RunSummary sum;
  t_ = s_.startTime;
  plannedEnd_ = s_.plannedEndTime();
  nextOutput_ = t_;
  nextCheckpoint_ = t_ + s_.checkpointInterval;
  cur_.phaseStart = t_;
  try {
    std::optional<coupling::LoadedCheckpoint> ck;
    if (o_.resume) {
      // The latest complete checkpoint (docs/checkpoint.md), checked before anything starts.
      const std::string dir = (fs::path(o_.runDir) / "checkpoints").string();
      ck = coupling::CheckpointStore::loadLatest(dir);
      for (const auto& why : ck->skipped) log_.warning("checkpoint skipped: " + why);
      resumeFrom_ = CouplerState::parse(ck->parts.at("coupler"),
                                        (fs::path(dir) / ck->entry.id / "coupler.state").string());
      if (resumeFrom_->configCrc != coupling::crc32Of(doc_.dump()))
        throw configError(s_.file + ": the configuration differs from the one checkpoint " +
                          ck->entry.id + " was written with; a resumed run uses the run's own "
                          "config.yaml unchanged");
      log_.info(fmt() << "resuming from checkpoint " << ck->entry.id << " at t = " << ck->entry.time
                      << " s (coupling step " << ck->entry.step << ", " << ck->entry.stage << ")");
    }
    start();
    handshake();
    if (ck) restartServices(*ck);
    agreeTimeSteps();
    if (resumeFrom_) {
      apply(*resumeFrom_);
      resendHeldBed_ = true;
    } else {
      // The DEM's initial state (held pre-flow request to the current time: nothing moves).
      dem_->send(Advance{Stage::PreFlow, t_, 0.0, true, {}, {}, {}, {}, {}, {}}, 0, t_);
      auto r = dem_->await<AdvanceReply>("AdvanceReply");
      checkClock(*dem_, r.reachedTime, t_);
      if (!r.particleFrames)
        throw peerError("dem_service sent no initial porosity and particle states");
      demState_ = std::move(r.particleFrames);
      r.particleFrames.reset();
      lastDem_ = r;
    }
    runSchedule();
    progress("done", true);
    shutdownPeers("run complete");
    out_->flush();
    children_.stopAll(std::chrono::milliseconds(3000));
    // A service that fails after its last reply (a crash, or a sanitizer report when it exits:
    // scripts/sanitize.sh) fails the run.
    if (auto failed = children_.failedChild()) throw Error(ExitCode::ChildFailed, *failed);
    sum.message = "run complete";
  } catch (const Error& e) {
    sum.exitCode = static_cast<int>(e.code());
    sum.message = e.what();
    // A numerical failure names its coupling step; any failure after a checkpoint names it.
    if (e.code() == ExitCode::Numerical)
      sum.message += fmt() << " (coupling step " << step_ << ", " << stageName(stage_) << " stage)";
    if (e.code() == ExitCode::Numerical || (store_ && !store_->entries().empty()))
      sum.message += "; " + lastCheckpointText();
    log_.error(sum.message);
    shutdownPeers(std::string("coupler stopping: ") + e.what());
    children_.stopAll(std::chrono::milliseconds(500));
    if (out_) {
      try {
        out_->flush();
      } catch (const std::exception& ex) {
        log_.error(std::string("could not flush the output: ") + ex.what());
      }
    }
  }
  sum.wallSeconds = since(wallStart_);
  const double exch = (dem_ ? dem_->codecSeconds() : 0) + (cfd_ ? cfd_->codecSeconds() : 0);
  const double exchCpu =
      (dem_ ? dem_->codecCpuSeconds() : 0) + (cfd_ ? cfd_->codecCpuSeconds() : 0);
  // Exchange = time in the coupled steps beyond the solvers' compute on the critical path
  // (encode, transfer, decode on both sides, latency), measured from the coupler's side.
  sum.exchangeSeconds = exchange_;
  sum.demSeconds = demSeconds_;
  sum.cfdSeconds = cfdSeconds_;
  sum.couplingSteps = step_;
  sum.simulatedTime = t_ - s_.startTime;
  // Status file: what happened, for scripts and for a person opening the run directory later.
  std::ostringstream st;
  st << "state: finished\nexit_code: " << sum.exitCode << "\nmessage: " << sum.message
     << "\nwall_seconds: " << sum.wallSeconds << "\ndem_seconds: " << demSeconds_
     << "\ncfd_seconds: " << cfdSeconds_ << "\ndem_compute_seconds: " << demCompute_
     << "\ncfd_compute_seconds: " << cfdCompute_ << "\ncoupler_codec_seconds: " << exch
     << "\ncoupler_codec_cpu_seconds: " << exchCpu << "\nexchange_seconds: " << sum.exchangeSeconds
     << "\ncoupling_steps: " << step_ << "\ndem_requests_sent_ahead: " << demSentAhead_
     << "\ncfd_requests_sent_ahead: " << cfdSentAhead_
     << "\nsimulated_seconds: " << sum.simulatedTime;
  if (out_) {
    const auto pos = out_->position();
    st << "\noutput_snapshots: " << pos.snapshots << "\nseries_rows: " << pos.seriesRows;
  }
  st << "\nlast_checkpoint: "
     << (store_ && !store_->entries().empty() ? store_->entries().back().id : std::string("none")) << "\n";
  try {
    fs::create_directories(o_.runDir);
    coupling::writeFileDurably((fs::path(o_.runDir) / "status.txt").string(), st.str());
  } catch (const std::exception& ex) {
    log_.error(std::string("could not write status.txt: ") + ex.what());
  }
  return sum;
}

}  // namespace

RunSummary runCoupled(const RunSettings& settings, const config::Document& doc,
                      const RunOptions& options) {
  Group g(settings, doc, options);
  return g.run();
}

}  // namespace armorflow::coupler
