// CURVE authentication of the service connection (docs/security.md): key files, and a service
// (runService, in this process) on tcp://127.0.0.2 facing clients that connect from
// 127.0.0.9 (ZeroMQ's "source;destination" endpoint syntax), so that the address the service
// logs is provably the peer's and not its own. The refused clients: no CURVE, a wrong server
// key, an authorised public key presented without its secret, a valid key that is not listed.
// For each: the solver handler is never called, the refusal is recorded with its reason (and
// the peer's address: always from ZAP, best effort before ZAP), and the client's PeerLink
// fails with the refusal, not with its start-up timeout.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "TempDir.hpp"
#include "armorflow/common/CurveKeyFile.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/wire/AccessLog.hpp"
#include "armorflow/wire/Curve.hpp"
#include "armorflow/wire/PeerLink.hpp"
#include "armorflow/wire/ServiceLoop.hpp"

using namespace armorflow;
using namespace armorflow::wire;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string tempDir(const std::string& tag) {
  return armorflow::testing::freshTempDir("curve-" + tag);
}

void writeText(const std::string& path, const std::string& text, mode_t mode = 0644) {
  std::ofstream(path) << text;
  ::chmod(path.c_str(), mode);
}

// The message of the Error thrown by f ("" if none), and its code.
template <class F>
std::pair<std::string, ExitCode> errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return {e.what(), e.code()};
  }
  return {"", ExitCode::Ok};
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

// ------------------------------------------------------------------ key files (no sockets)

TEST(CurveKeys, Z85ValidityFollowsRfc32) {
  const CurveKeyPair kp = generateCurveKeyPair();
  EXPECT_TRUE(isZ85Key(kp.publicKey));
  EXPECT_TRUE(isZ85Key(kp.secretKey));
  EXPECT_FALSE(isZ85Key(kp.publicKey.substr(1)));  // 39 characters
  EXPECT_FALSE(isZ85Key(kp.publicKey + "0"));      // 41
  std::string quote = kp.publicKey;
  quote[7] = '"';  // not in the alphabet
  EXPECT_FALSE(isZ85Key(quote));
  // "%nSc0" is 0xFFFFFFFF, the largest 5-character group; "%nSc1" would be 2^32.
  EXPECT_TRUE(isZ85Key("%nSc0" + std::string(35, '0')));
  EXPECT_FALSE(isZ85Key("%nSc1" + std::string(35, '0')));
  EXPECT_FALSE(isZ85Key(std::string(35, '0') + "%nSc1"));
  EXPECT_EQ(curvePublicKey(kp.secretKey), kp.publicKey);
}

TEST(CurveKeys, KeygenWritesAPairWithAPrivateSecretAndNeverOverwrites) {
  const std::string dir = tempDir("keygen") + "/keys";
  const KeyPairFiles f = writeCurveKeyPair(dir, "coupler");
  struct stat st {};
  ASSERT_EQ(::stat(f.secretFile.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  ASSERT_EQ(::stat(f.publicFile.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  ASSERT_EQ(::stat(dir.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  const std::string secret = readCurveKeyFile(f.secretFile, KeyKind::Secret);
  EXPECT_EQ(readCurveKeyFile(f.publicFile, KeyKind::Public), f.publicKey);
  EXPECT_EQ(curvePublicKey(secret), f.publicKey);
  // The public file is a valid authorised-keys file naming the key.
  const auto listed = readAuthorisedKeys(f.publicFile);
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].key, f.publicKey);
  EXPECT_EQ(listed[0].name, "coupler");

  const auto [msg, code] = errorOf([&] { writeCurveKeyPair(dir, "coupler"); });
  EXPECT_EQ(code, ExitCode::Io);
  EXPECT_TRUE(contains(msg, f.secretFile + "' exists: refusing to overwrite")) << msg;
  EXPECT_EQ(readCurveKeyFile(f.secretFile, KeyKind::Secret), secret);  // untouched
  EXPECT_EQ(errorOf([&] { writeCurveKeyPair(dir, "../x"); }).second, ExitCode::Usage);
}

TEST(CurveKeys, BadKeyFilesAreRefusedNamingFileLineAndValue) {
  const std::string dir = tempDir("badkeys");
  const CurveKeyPair kp = generateCurveKeyPair();

  auto [missing, c1] = errorOf([&] { readCurveKeyFile(dir + "/none.key", KeyKind::Public); });
  EXPECT_EQ(c1, ExitCode::Config);
  EXPECT_TRUE(contains(missing, "public key file '" + dir + "/none.key' does not exist"))
      << missing;
  EXPECT_TRUE(contains(missing, "armorflow keygen")) << missing;

  writeText(dir + "/short.key", "# a comment\n\n" + kp.publicKey.substr(0, 30) + " coupler\n");
  auto [shortKey, c2] = errorOf([&] { readCurveKeyFile(dir + "/short.key", KeyKind::Public); });
  EXPECT_EQ(c2, ExitCode::Config);
  EXPECT_TRUE(contains(shortKey,
                       dir + "/short.key:3: '" + kp.publicKey.substr(0, 30) + "' (30 characters)"))
      << shortKey;
  EXPECT_TRUE(contains(shortKey, "expected 40 characters of Z85")) << shortKey;

  writeText(dir + "/two.key", kp.publicKey + "\n" + generateCurveKeyPair().publicKey + "\n");
  EXPECT_TRUE(contains(errorOf([&] { readCurveKeyFile(dir + "/two.key", KeyKind::Public); }).first,
                       "holds 2 keys: expected exactly one"));

  writeText(dir + "/open.key_secret", kp.secretKey + "\n", 0644);
  auto [open, c3] = errorOf([&] { readCurveKeyFile(dir + "/open.key_secret", KeyKind::Secret); });
  EXPECT_EQ(c3, ExitCode::Config);
  EXPECT_TRUE(contains(open, "has mode 0644: expected no access for group and others (chmod 600"))
      << open;

  // '#' is a Z85 character, but never the first of a key (84 x 85^4 > 2^32): a word starting
  // with '#' is a comment, one containing '#' may be a key.
  EXPECT_FALSE(isZ85Key("#" + kp.publicKey.substr(1)));
  // A key with a '#' inside that differs from kp's: kp's own key may already hold a '#' at a
  // given place (1 in 85), so the '#' goes at its first place after the first that holds none.
  std::string hashKey = kp.publicKey;
  hashKey[hashKey.find_first_not_of('#', 1)] = '#';
  ASSERT_NE(hashKey, kp.publicKey);
  ASSERT_TRUE(isZ85Key(hashKey));
  writeText(dir + "/auth", "# admitted couplers\n#" + kp.publicKey.substr(1) + " commented out\n" +
                               kp.publicKey + " coupler on host a\n" + hashKey + "\n");
  const auto keys = readAuthorisedKeys(dir + "/auth");
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0].name, "coupler on host a");
  EXPECT_EQ(keys[1].key, hashKey);
  EXPECT_EQ(keys[1].line, 4);

  writeText(dir + "/dup", kp.publicKey + " a\n" + kp.publicKey + " b\n");
  EXPECT_TRUE(contains(errorOf([&] { readAuthorisedKeys(dir + "/dup"); }).first,
                       dir + "/dup:2: key " + kp.publicKey + " is listed twice"));
  writeText(dir + "/empty", "# nobody\n");
  EXPECT_TRUE(contains(errorOf([&] { readAuthorisedKeys(dir + "/empty"); }).first, "lists no key"));
}

// ------------------------------------------------------------------ a CURVE service

namespace {

class CountingSolver : public SolverHandler {
 public:
  std::atomic<int> calls{0};
  HelloReply hello(const Hello&) override {
    ++calls;
    return {"counting", "1", Role::Dem, {}};
  }
  SetupReply setup(const RunSetup&) override { return (++calls, SetupReply{}); }
  void timeStep(const TimeStep&) override { ++calls; }
  AdvanceReply advance(const Advance& a, const Header&) override {
    ++calls;
    AdvanceReply r;
    r.reachedTime = a.targetTime;
    return r;
  }
  OutputReply output(const OutputRequest&) override { return (++calls, OutputReply{}); }
  CheckpointReply checkpoint(const CheckpointRequest&) override {
    return (++calls, CheckpointReply{});
  }
  void restart(const RestartRequest&) override { ++calls; }
};

struct CurveService {
  CurveKeyPair server = generateCurveKeyPair(), coupler = generateCurveKeyPair();
  std::string endpoint;
  AccessLog access;
  CountingSolver solver;
  std::atomic<bool> stop{false};
  std::thread thread;
  int rc = -1;
  std::string error;

  explicit CurveService(const std::string& ep) : endpoint(ep), access("curve_test_service", ep) {
    ServiceOptions o;
    o.endpoint = ep;
    o.role = Role::Dem;
    o.name = "curve_test_service";
    o.idleTimeout = 20000ms;
    o.stop = &stop;
    o.curve = {true, true, server.publicKey, server.secretKey, ""};
    o.authorisedKeys = {{coupler.publicKey, "coupler", 1}};
    o.authorisedKeysFile = "<test>";
    o.access = &access;
    thread = std::thread([this, o] {
      try {
        rc = runService(o, solver);
      } catch (const std::exception& e) {
        error = e.what();
      }
    });
  }
  ~CurveService() {
    stop = true;
    thread.join();
  }
};

int port(int offset) { return 21000 + (::getpid() % 20000) + offset; }

struct Attempt {
  std::string message;
  ExitCode code = ExitCode::Ok;
  double seconds = 0;  // from the first send to the error
};

// A coupler-side PeerLink from 127.0.0.9 sends Hello and waits for the reply.
Attempt helloFrom(const std::string& serviceEp, const CurveOptions& curve) {
  zmq::context_t ctx(1);
  PeerOptions p;
  p.name = "curve_test_service";
  p.endpoint = "tcp://127.0.0.9:0;" + serviceEp.substr(6);  // "tcp://SRC:0;DST:PORT"
  p.role = Role::Dem;
  p.connectTimeout = 20000ms;
  p.curve = curve;
  PeerLink link(ctx, p);
  Attempt a;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    link.send(Hello{"test", "1", Role::Dem}, 0, 0.0);
    const HelloReply r = link.await<HelloReply>("HelloReply");
    a.message = "HelloReply from " + r.solverName;
  } catch (const Error& e) {
    a.message = e.what();
    a.code = e.code();
  }
  a.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return a;
}

}  // namespace

TEST(CurveService, AdmitsOnlyListedKeysAndProcessesNothingFromOthers) {
  const std::string ep = "tcp://127.0.0.2:" + std::to_string(port(0));
  CurveService svc(ep);
  const CurveKeyPair intruder = generateCurveKeyPair();
  const CurveOptions noKey{};
  const CurveOptions wrongServer{true, false, svc.coupler.publicKey, svc.coupler.secretKey,
                                 intruder.publicKey};
  // An attacker who knows the coupler's public key but not its secret.
  const CurveOptions forged{true, false, svc.coupler.publicKey, intruder.secretKey,
                            svc.server.publicKey};
  const CurveOptions unlisted{true, false, intruder.publicKey, intruder.secretKey,
                              svc.server.publicKey};
  const CurveOptions good{true, false, svc.coupler.publicKey, svc.coupler.secretKey,
                          svc.server.publicKey};
  // The bound for "refused, not timed out": the client's start-up timeout (20 s). A refusal
  // that is not recognised as one ends in ExitCode::Timeout after exactly that long.
  const double timeout = 20.0;

  struct Case {
    const char* name;
    CurveOptions curve;
    std::vector<std::string> clientSays;  // any one of them
    std::string serviceSays;              // fragment of the refusal reason
  };
  const std::vector<Case> cases = {
      {"no key",
       noKey,
       {"requires CURVE, but the coupler connects without it", "failed the ZeroMQ hand-shake"},
       ""},
      {"wrong server key",
       wrongServer,
       {"the CURVE hand-shake with curve_test_service"},
       "cryptographic check"},
      {"forged public key",
       forged,
       {"the CURVE hand-shake with curve_test_service"},
       "cryptographic check"},
      {"valid but unlisted key",
       unlisted,
       {"refused the coupler's CURVE key " + intruder.publicKey + " (ZAP status 400)"},
       "the key is not in the authorised keys"},
  };
  // Before ZAP the peer's address is read on a race with the closing connection
  // (ConnectionMonitor.hpp): it may be missing, never wrong. Each case is tried at least 3
  // times and until one refusal carries the address (at most 20 times).
  constexpr int kMinAttempts = 3, kMaxAttempts = 20;
  for (const auto& c : cases) {
    const std::size_t before = svc.access.records().size();  // far below kMaxRecords here
    auto mine = [&] {
      const auto all = svc.access.records();
      return std::vector<AccessRecord>(all.begin() + static_cast<long>(before), all.end());
    };
    int attempts = 0, withAddress = 0;
    while (attempts < kMaxAttempts && (attempts < kMinAttempts || withAddress == 0)) {
      const Attempt a = helloFrom(ep, c.curve);
      ++attempts;
      std::printf("%-22s attempt %d: refused after %.1f ms: %s\n", c.name, attempts,
                  a.seconds * 1e3, a.message.c_str());
      EXPECT_EQ(a.code, ExitCode::Peer) << c.name << ": " << a.message;
      bool named = false;
      for (const auto& s : c.clientSays) named |= contains(a.message, s);
      EXPECT_TRUE(named) << c.name << ": " << a.message;
      EXPECT_LT(a.seconds, timeout) << c.name;
      // The service records each refusal from its own threads: wait for it (not a timing test:
      // a missing record fails after 5 s).
      const auto deadline = std::chrono::steady_clock::now() + 5s;
      while (mine().size() < static_cast<std::size_t>(attempts) &&
             std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(5ms);
      withAddress = 0;
      for (const auto& r : mine()) withAddress += r.address.empty() ? 0 : 1;
    }
    EXPECT_EQ(svc.solver.calls.load(), 0) << c.name << ": a refused client reached the solver";
    EXPECT_EQ(svc.access.admittedCount(), 0) << c.name;
    const auto records = mine();
    EXPECT_GE(static_cast<int>(records.size()), attempts) << c.name;  // a client may retry
    for (const auto& r : records) {
      EXPECT_FALSE(r.admitted);
      EXPECT_TRUE(contains(r.reason, c.serviceSays)) << c.name << ": " << r.reason;
      if (!r.address.empty()) {
        EXPECT_EQ(r.address, "127.0.0.9") << c.name;
      }
      if (c.curve.enabled && c.curve.publicKey == intruder.publicKey) {
        EXPECT_EQ(r.key, intruder.publicKey);
      }
    }
    std::printf("%-22s %zu refusals recorded, %d with the peer's address\n", c.name, records.size(),
                withAddress);
    EXPECT_GE(withAddress, 1) << c.name;
  }

  // The service is unharmed: the listed coupler gets its reply.
  const Attempt ok = helloFrom(ep, good);
  EXPECT_EQ(ok.code, ExitCode::Ok) << ok.message;
  EXPECT_EQ(ok.message, "HelloReply from counting");
  EXPECT_EQ(svc.solver.calls.load(), 1);
  ASSERT_EQ(svc.access.admittedCount(), 1);
  const auto last = svc.access.records().back();
  EXPECT_TRUE(last.admitted);
  EXPECT_EQ(last.address, "127.0.0.9");
  EXPECT_EQ(last.key, svc.coupler.publicKey);
  EXPECT_EQ(last.name, "coupler");
  EXPECT_TRUE(svc.error.empty()) << svc.error;
}

TEST(CurveService, PlainListenOnANonLoopbackEndpointIsRefusedBeforeBinding) {
  CountingSolver solver;
  ServiceOptions o;
  o.endpoint = "tcp://0.0.0.0:" + std::to_string(port(1));
  o.name = "curve_test_service";
  const auto [msg, code] = errorOf([&] { runService(o, solver); });
  EXPECT_EQ(code, ExitCode::Config);
  EXPECT_TRUE(contains(msg, "refusing to listen on " + o.endpoint + " without CURVE")) << msg;
  EXPECT_TRUE(contains(msg, "--curve-secret FILE and --authorized-keys FILE")) << msg;
  EXPECT_TRUE(contains(msg, "--allow-plain-remote")) << msg;
}
