// CURVE between the coupler and the services, with the real programs (docs/security.md):
// `armorflow keygen`, the checks of the security keys before anything starts, the services'
// command line, a coupled run with CURVE (across two network namespaces when root and
// `ip netns` are available, else on distinct loopback addresses; the test prints which), and
// couplers that are refused: without CURVE, expecting a wrong service key, and with a valid key
// the service does not list. A refused coupler reaches nothing (the service counts 0 messages),
// the service logs the refusal with the coupler's address, and the coupler ends with the
// refusal (exit 3) well inside its start-up timeout instead of running into it (exit 5).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "Process.hpp"

using namespace armorflow::testing;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

int port(int offset) { return 23000 + (::getpid() % 20000) + offset; }

// The key of a public key file (the line after the comments).
std::string publicKeyOf(const std::string& file) {
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') return line.substr(0, 40);
  return "";
}

struct Keys {
  std::string dir, coupler, dem, cfd;  // the public keys
  std::string authorized;              // authorized_keys with the coupler's key
};

// Key pairs for the coupler and both services, made with `armorflow keygen`.
Keys makeKeys(const std::string& base) {
  Keys k;
  k.dir = base + "/keys";
  for (const char* name : {"coupler", "dem_service", "cfd_service"}) {
    const auto r = run({bin("armorflow"), "keygen", "--out", k.dir, "--name", name}, base);
    EXPECT_EQ(r.code, 0) << r.err;
  }
  k.coupler = publicKeyOf(k.dir + "/coupler.key");
  k.dem = publicKeyOf(k.dir + "/dem_service.key");
  k.cfd = publicKeyOf(k.dir + "/cfd_service.key");
  k.authorized = k.dir + "/authorized_keys";
  fs::copy_file(k.dir + "/coupler.key", k.authorized);
  return k;
}

std::vector<std::string> curveArgs(const Keys& k, const std::string& service) {
  return {"--curve-secret", k.dir + "/" + service + ".key_secret", "--authorized-keys",
          k.authorized};
}

// The log time ("[   0.138] ...") of the first line containing `pattern`, s; -1 if none.
double logTime(const std::string& text, const std::string& pattern) {
  const auto at = text.find(pattern);
  if (at == std::string::npos) return -1;
  const auto start = text.rfind('[', at);
  return start == std::string::npos ? -1 : std::atof(text.c_str() + start + 1);
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST(Security, KeygenWritesAPrivateKeyPairAndRefusesToOverwrite) {
  const std::string dir = tempDir("sec-keygen");
  const auto r =
      run({bin("armorflow"), "keygen", "--out", dir + "/k", "--name", "dem_service"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::stat((dir + "/k/dem_service.key_secret").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  ASSERT_EQ(::stat((dir + "/k/dem_service.key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  const std::string pub = publicKeyOf(dir + "/k/dem_service.key");
  EXPECT_EQ(pub.size(), 40u);
  EXPECT_TRUE(contains(r.out, "public key " + pub)) << r.out;
  EXPECT_TRUE(contains(readFile(dir + "/k/dem_service.key"), pub + " dem_service\n"));

  const auto again =
      run({bin("armorflow"), "keygen", "--out", dir + "/k", "--name", "dem_service"}, dir);
  EXPECT_EQ(again.code, 7) << again.err;
  EXPECT_TRUE(contains(again.err, "dem_service.key_secret' exists: refusing to overwrite a key"))
      << again.err;
  EXPECT_EQ(publicKeyOf(dir + "/k/dem_service.key"), pub);
  const auto noDir = run({bin("armorflow"), "keygen", "--name", "x"}, dir);
  EXPECT_EQ(noDir.code, 1) << noDir.err;
}

TEST(Security, BadSecuritySettingsAreRefusedBeforeAnythingStarts) {
  const std::string dir = tempDir("sec-config");
  const Keys k = makeKeys(dir);
  std::ofstream(dir + "/bad.key") << "# a public key file\n"
                                  << k.dem.substr(0, 39) << "\" dem_service\n";
  fs::copy_file(k.dir + "/coupler.key_secret", dir + "/open.key_secret");
  ::chmod((dir + "/open.key_secret").c_str(), 0644);
  std::ofstream(dir + "/bad_authorized") << "not-a-key coupler\n";
  fs::create_directories(dir + "/nokeys");
  const std::string remote = "services.dem.endpoint=tcp://10.1.2.3:" + std::to_string(port(0));
  struct Case {
    std::vector<std::string> sets;
    int code;
    std::vector<std::string> expected;
  };
  const std::vector<Case> cases = {
      {{"services.dem.launch=false", remote, "security.curve=off"},
       2,
       {"key 'services.dem.endpoint' = 'tcp://10.1.2.3:",
        "is not a loopback endpoint and security.curve = off",
        "neither authenticated nor encrypted", "security.allow_plain_remote: true"}},
      {{"services.dem.launch=false", remote, "security.curve=off",
        "security.allow_plain_remote=true"},
       0,
       {"valid"}},
      {{"services.dem.launch=false", remote, "security.keys_dir=" + dir + "/nokeys"},
       2,
       {"key 'security.coupler_key' = 'coupler.key_secret'",
        dir + "/nokeys/coupler.key_secret' does not exist", "armorflow keygen",
        "CURVE is on for dem_service at tcp://10.1.2.3:",
        "security.curve = auto and the endpoint is not loopback"}},
      {{"security.curve=on", "security.keys_dir=" + k.dir,
        "services.dem.public_key=" + dir + "/bad.key"},
       2,
       {"key 'services.dem.public_key'", dir + "/bad.key:2: '",
        "(40 characters) is not a CURVE key", "expected 40 characters of Z85"}},
      {{"security.curve=on", "security.keys_dir=" + k.dir,
        "security.coupler_key=" + dir + "/open.key_secret"},
       2,
       {"key 'security.coupler_key'", "has mode 0644: expected no access for group and others",
        "chmod 600"}},
      {{"security.curve=on", "security.keys_dir=" + k.dir,
        "security.authorized_keys=" + dir + "/bad_authorized"},
       2,
       {"key 'security.authorized_keys'", dir + "/bad_authorized:1: 'not-a-key'",
        "is not a CURVE key"}},
      {{"security.curve=always"}, 2, {"security.curve", "one of: auto, on, off"}},
  };
  const std::string config = src("tests/integration/configs/tiny.yaml");
  for (const auto& c : cases) {
    std::vector<std::string> a = {bin("armorflow"), "check", config};
    for (const auto& s : c.sets) a.insert(a.end(), {"--set", s});
    const auto r = run(a, dir);
    EXPECT_EQ(r.code, c.code) << c.sets[0] << "\n" << r.err;
    for (const auto& frag : c.expected)
      EXPECT_TRUE(contains(r.err + r.out, frag)) << "missing '" << frag << "' in:\n"
                                                 << r.err << r.out;
  }
  // `run` refuses the same way and starts nothing.
  const auto r = run(
      {bin("armorflow"), "run", config, "--out", dir + "/run", "--set", "services.dem.launch=false",
       "--set", remote, "--set", "security.keys_dir=" + dir + "/nokeys"},
      dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/run")) << "the run directory was created";
}

TEST(Security, ServiceRefusesPlainRemoteListeningAndBadKeyOptions) {
  const std::string dir = tempDir("sec-cli");
  const Keys k = makeKeys(dir);
  const std::string any = "tcp://0.0.0.0:" + std::to_string(port(1));
  auto r = run({bin("dem_service"), "--listen", any}, dir, 10s);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "refusing to listen on " + any + " without CURVE")) << r.err;
  EXPECT_TRUE(contains(r.err, "--curve-secret FILE and --authorized-keys FILE")) << r.err;
  r = run(
      {bin("dem_service"), "--listen", any, "--curve-secret", k.dir + "/dem_service.key_secret"},
      dir, 10s);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "--curve-secret needs --authorized-keys")) << r.err;
  r = run({bin("dem_service"), "--listen", any, "--curve-secret", k.dir + "/dem_service.key",
           "--authorized-keys", k.authorized},
          dir, 10s);  // the public file: a key and a name, not a secret
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--curve-secret: " + k.dir +
                                  "/dem_service.key:3: unexpected text after the secret key"))
      << r.err;
}

TEST(Security, CoupledRunWithCurve) {
  const std::string tag = std::to_string(::getpid() % 100000);
  const std::string net = "10.232." + std::to_string(::getpid() % 250 + 1);
  const std::string script = src("tests/integration/netns.sh");
  const bool haveNetns =
      std::system((script + " up s" + tag + " " + net + " 2>/dev/null").c_str()) == 0;
  std::vector<std::string> inA, inB;
  std::string demHost = "127.0.0.2", cfdHost = "127.0.0.3", couplerAddress = "127.0.0.1";
  // Loopback stays plain under security.curve: auto; the fallback asks for CURVE explicitly.
  std::string curve = "on";
  if (haveNetns) {
    const std::string ip = fs::exists("/usr/sbin/ip") ? "/usr/sbin/ip" : "/sbin/ip";
    inA = {ip, "netns", "exec", "af-a-s" + tag};
    inB = {ip, "netns", "exec", "af-b-s" + tag};
    demHost = couplerAddress = net + ".1";
    cfdHost = net + ".2";
    curve = "auto";
    std::printf(
        "variant: two network namespaces af-a-s%s (coupler, DEM: %s) and af-b-s%s (CFD: %s) "
        "joined by a veth pair; security.curve = auto\n",
        tag.c_str(), demHost.c_str(), tag.c_str(), cfdHost.c_str());
  } else {
    std::printf(
        "variant: network namespaces unavailable here; distinct loopback addresses, "
        "security.curve = on\n");
  }
  std::fflush(stdout);
  auto with = [](std::vector<std::string> prefix, const std::vector<std::string>& cmd) {
    prefix.insert(prefix.end(), cmd.begin(), cmd.end());
    return prefix;
  };
  const std::string dir = tempDir("sec-run");
  const Keys k = makeKeys(dir);
  const std::string demEp = "tcp://" + demHost + ":" + std::to_string(port(2));
  const std::string cfdEp = "tcp://" + cfdHost + ":" + std::to_string(port(3));
  std::vector<std::string> demCmd = {bin("dem_service"), "--listen", demEp};
  std::vector<std::string> cfdCmd = {bin("cfd_service"), "--listen", cfdEp};
  for (const auto& a : curveArgs(k, "dem_service")) demCmd.push_back(a);
  for (const auto& a : curveArgs(k, "cfd_service")) cfdCmd.push_back(a);
  Proc dem = spawn(with(inA, demCmd), dir + "/dem.out", dir + "/dem.err");
  Proc cfd = spawn(with(inB, cfdCmd), dir + "/cfd.out", dir + "/cfd.err");
  EXPECT_TRUE(
      waitFor(dir + "/dem.err", "listening on " + demEp + " (CURVE, public key " + k.dem, 10s))
      << readFile(dir + "/dem.err");
  EXPECT_TRUE(
      waitFor(dir + "/cfd.err", "listening on " + cfdEp + " (CURVE, public key " + k.cfd, 10s))
      << readFile(dir + "/cfd.err");
  const auto r =
      run(with(inA, {bin("armorflow"), "run", src("tests/integration/configs/tiny.yaml"), "--out",
                     dir + "/run", "--set", "services.dem.launch=false", "--set",
                     "services.dem.endpoint=" + demEp, "--set", "services.cfd.launch=false",
                     "--set", "services.cfd.endpoint=" + cfdEp, "--set", "security.curve=" + curve,
                     "--set", "security.keys_dir=" + k.dir}),
          dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "CURVE on the connection to dem_service: its key " + k.dem)) << r.err;
  EXPECT_TRUE(contains(r.err, "CURVE on the connection to cfd_service: its key " + k.cfd)) << r.err;
  EXPECT_EQ(waitExit(dem, 10s).value_or(-1), 0) << readFile(dir + "/dem.err");
  EXPECT_EQ(waitExit(cfd, 10s).value_or(-1), 0) << readFile(dir + "/cfd.err");
  killGroup(dem);
  killGroup(cfd);
  // Each service admitted the coupler's key, from the coupler's address (across the veth pair
  // for the CFD when namespaces are used).
  for (const auto& [log, ep] :
       {std::pair{dir + "/dem.err", demEp}, std::pair{dir + "/cfd.err", cfdEp}}) {
    const std::string text = readFile(log);
    EXPECT_TRUE(contains(text, "admitted a connection on " + ep + " from " + couplerAddress +
                                   ", CURVE key " + k.coupler + " (coupler)"))
        << text;
    EXPECT_FALSE(contains(text, "refused")) << text;
  }
  EXPECT_EQ(h5py(dir + "/run/results.h5", "sorted(set(int(s) for s in f['series/stage'][:]))"),
            "[1, 2, 3, 4]");
  if (haveNetns) std::system((script + " down s" + tag).c_str());
}

TEST(Security, LaunchedServicesGetTheirKeysAndOnlyAdmitTheCoupler) {
  const std::string dir = tempDir("sec-launch");
  const Keys k = makeKeys(dir);
  const std::string config = src("tests/integration/configs/tiny.yaml");
  const auto r = run({bin("armorflow"), "run", config, "--out", dir + "/run", "--set",
                      "security.curve=on", "--set", "security.keys_dir=" + k.dir},
                     dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(publicKeyOf(dir + "/run/authorized_keys"), k.coupler);
  for (const char* svc : {"dem_service", "cfd_service"}) {
    const std::string text = readFile(dir + "/run/logs/" + svc + ".log");
    EXPECT_TRUE(contains(
        text, "(CURVE, public key " + (std::string(svc) == "dem_service" ? k.dem : k.cfd) +
                  "; admits the 1 keys of " + fs::absolute(dir + "/run/authorized_keys").string()))
        << text;
    EXPECT_TRUE(contains(text, "CURVE key " + k.coupler + " (coupler)")) << text;
  }
  // A launched service on a non-loopback address of this machine: CURVE under auto, and plain
  // only with the explicit opt-out (which the coupler hands on to the child).
  std::string host;
  if (FILE* p = ::popen("hostname -I 2>/dev/null", "r")) {
    char buf[256] = {};
    if (std::fgets(buf, sizeof buf, p))
      host = std::string(buf).substr(0, std::string(buf).find_first_of(" \n"));
    ::pclose(p);
  }
  if (host.empty() || host.find(':') != std::string::npos || host.rfind("127.", 0) == 0) {
    std::printf("no non-loopback IPv4 address here: the launched non-loopback case is skipped\n");
  } else {
    const std::string ep = "tcp://" + host + ":" + std::to_string(port(5));
    const auto a = run({bin("armorflow"), "run", config, "--out", dir + "/run-auto", "--set",
                        "services.dem.endpoint=" + ep, "--set", "security.keys_dir=" + k.dir},
                       dir);
    EXPECT_EQ(a.code, 0) << a.err;
    EXPECT_TRUE(contains(a.err, "CURVE on the connection to dem_service")) << a.err;
    EXPECT_FALSE(contains(a.err, "CURVE on the connection to cfd_service")) << a.err;  // ipc: plain
    const auto p = run({bin("armorflow"), "run", config, "--out", dir + "/run-plain", "--set",
                        "services.dem.endpoint=" + ep, "--set", "security.curve=off", "--set",
                        "security.allow_plain_remote=true"},
                       dir);
    EXPECT_EQ(p.code, 0) << p.err;
    EXPECT_TRUE(contains(p.err, "plain connection to dem_service at " + ep)) << p.err;
    EXPECT_TRUE(
        contains(readFile(dir + "/run-plain/logs/dem_service.log"), "listening on " + ep + "\n"));
  }
  // A launched service whose secret is not the pair of the public key the coupler expects.
  const auto bad = run({bin("armorflow"), "run", config, "--out", dir + "/run2", "--set",
                        "security.curve=on", "--set", "security.keys_dir=" + k.dir, "--set",
                        "services.dem.secret_key=cfd_service.key_secret"},
                       dir);
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_TRUE(contains(bad.err, "keys 'services.dem.secret_key' = '" + k.dir +
                                    "/cfd_service.key_secret' and "
                                    "'services.dem.public_key' = '" +
                                    k.dir + "/dem_service.key' are not one key pair"))
      << bad.err;
  EXPECT_EQ(bad.err.find("(pid "), std::string::npos) << "a process was started:\n" << bad.err;
}

TEST(Security, RefusedCouplersReachNothingAndAreLoggedWithTheirAddress) {
  const std::string dir = tempDir("sec-refuse");
  const Keys k = makeKeys(dir);
  const auto intruder =
      run({bin("armorflow"), "keygen", "--out", dir + "/intruder", "--name", "intruder"}, dir);
  ASSERT_EQ(intruder.code, 0) << intruder.err;
  const std::string intruderKey = publicKeyOf(dir + "/intruder/intruder.key");
  const std::string demEp = "tcp://127.0.0.2:" + std::to_string(port(4));
  std::vector<std::string> demCmd = {bin("dem_service"), "--listen", demEp};
  for (const auto& a : curveArgs(k, "dem_service")) demCmd.push_back(a);
  Proc dem = spawn(demCmd, dir + "/dem.out", dir + "/dem.err");
  ASSERT_TRUE(waitFor(dir + "/dem.err", "listening on " + demEp + " (CURVE", 10s))
      << readFile(dir + "/dem.err");

  // The bound that tells a refusal from a time-out: the coupler's start-up timeout. A refusal
  // the coupler did not recognise would end the run only after it, with exit code 5.
  const double startupTimeout = 60;
  struct Case {
    const char* name;
    std::vector<std::string> sets;
    std::vector<std::string> couplerSays;  // any of them
    std::string serviceSays;               // in the refusal line
  };
  const std::vector<Case> cases = {
      {"no key (plain coupler)",
       {"security.curve=off"},
       {"dem_service at " + demEp + " requires CURVE, but the coupler connects without it",
        "dem_service at " + demEp + " failed the ZeroMQ hand-shake"},
       "CURVE key none or not known: "},
      {"wrong key (expects another service key)",
       {"security.curve=on", "services.dem.public_key=cfd_service.key"},
       {"the CURVE hand-shake with dem_service at " + demEp + " failed"},
       "the CURVE hand-shake failed its cryptographic check"},
      {"valid key, not listed",
       {"security.curve=on", "security.coupler_key=" + dir + "/intruder/intruder.key_secret"},
       {"dem_service at " + demEp + " refused the coupler's CURVE key " + intruderKey +
        " (ZAP status 400)"},
       "from 127.0.0.1, CURVE key " + intruderKey + ": the key is not in the authorised keys (" +
           k.authorized + ")"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> a = {bin("armorflow"),
                                  "run",
                                  src("tests/integration/configs/tiny.yaml"),
                                  "--out",
                                  dir + "/run-" + std::to_string(&c - cases.data()),
                                  "--set",
                                  "services.dem.launch=false",
                                  "--set",
                                  "services.dem.endpoint=" + demEp,
                                  "--set",
                                  "security.keys_dir=" + k.dir,
                                  "--set",
                                  "coupling.startup_timeout=" + std::to_string(startupTimeout)};
    for (const auto& s : c.sets) a.insert(a.end(), {"--set", s});
    const auto r = run(a, dir, 120s);
    const double detected =
        logTime(r.err, "ERROR   coupler:") - logTime(r.err, "connecting to dem_service");
    std::printf("%-40s exit %d after %.2f s wall; refusal seen %.3f s after connecting\n", c.name,
                r.code, r.seconds, detected);
    std::fflush(stdout);  // before the next fork, or the child repeats the buffer
    EXPECT_EQ(r.code, 3) << c.name << "\n" << r.err;
    bool named = false;
    for (const auto& s : c.couplerSays) named |= contains(r.err, s);
    EXPECT_TRUE(named) << c.name << "\n" << r.err;
    EXPECT_LT(r.seconds, startupTimeout) << c.name;
    EXPECT_TRUE(waitFor(dir + "/dem.err", c.serviceSays, 5s)) << c.name << "\n"
                                                              << readFile(dir + "/dem.err");
  }
  // Every refusal line names the service's endpoint and the peer's address, or says that the
  // address could not be read (before ZAP it is read on a race, ConnectionMonitor.hpp).
  const std::string log = readFile(dir + "/dem.err");
  int refusals = 0, withAddress = 0;
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    if (!contains(line, "refused a connection on " + demEp + " from ")) continue;
    ++refusals;
    withAddress += contains(line, " from 127.0.0.1, ") ? 1 : 0;
    EXPECT_TRUE(contains(line, " from 127.0.0.1, ") ||
                contains(line, "from an address that could not be read"))
        << line;
  }
  std::printf("service log: %d refusal lines, %d with the coupler's address\n", refusals,
              withAddress);
  std::fflush(stdout);
  EXPECT_GE(refusals, 3) << log;
  EXPECT_GE(withAddress, 1) << log;  // the ZAP refusal always has it
  // Nothing reached the solver.
  ::kill(dem.pid, SIGTERM);
  EXPECT_EQ(waitExit(dem, 10s).value_or(-1), 130);
  EXPECT_TRUE(contains(readFile(dir + "/dem.err"), "stopped by signal after 0 messages received"))
      << readFile(dir + "/dem.err");
  EXPECT_FALSE(contains(readFile(dir + "/dem.err"), "admitted")) << readFile(dir + "/dem.err");
  killGroup(dem);
}
