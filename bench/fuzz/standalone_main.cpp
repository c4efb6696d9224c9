// A main() for the libFuzzer harnesses in builds without libFuzzer (GCC, the CI smoke; see
// docs/fuzzing.md), in the manner of OSS-Fuzz's StandaloneFuzzTargetMain: it links with the same
// LLVMFuzzerTestOneInput source as the libFuzzer target and
//
//   1. runs every file given (or every regular file of a folder given, in name order) once, as is;
//   2. then runs -mutations=N inputs made from those files by a seeded pseudo-random generator
//      (the same inputs on every machine and compiler): bit flips, random bytes set, inserted and
//      erased, parts copied within the input, splices of two inputs, dictionary tokens inserted or
//      written over, ASCII numbers replaced. Each input stacks 1 to 5 such changes on a seed or,
//      every other time, on the previous input.
//
// There is no coverage feedback: this is a regression smoke, not a fuzzer. A harness that aborts,
// traps or throws out of LLVMFuzzerTestOneInput kills the process (non-zero exit); the input that
// did it is written to the -artifact file first (default ./crash-<program>), so that it can be
// replayed with this driver or with the libFuzzer build.
//
//   fuzz_config_standalone [-mutations=N] [-seed=S] [-dict=FILE] [-max_len=BYTES] [-artifact=PATH]
//                          FILE_OR_DIR...
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
// Present in sanitizer builds: called when a sanitizer reports and exits (no signal is raised).
extern "C" void __sanitizer_set_death_callback(void (*callback)()) __attribute__((weak));

namespace fs = std::filesystem;

namespace {

using Bytes = std::string;

// What the crash handler writes: the input being run (set before each call).
const std::uint8_t* gCurrent = nullptr;
std::size_t gCurrentSize = 0;
std::string gArtifact;        // file name for the failing input
std::string gCurrentName;     // "seeds/x.yaml" or "mutation 123"
bool gReported = false;

void writeCurrent() {
  if (gReported || gArtifact.empty()) return;
  gReported = true;
  const int fd = ::open(gArtifact.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    std::size_t done = 0;
    while (gCurrent && done < gCurrentSize) {
      const ssize_t w = ::write(fd, gCurrent + done, gCurrentSize - done);
      if (w <= 0) break;
      done += static_cast<std::size_t>(w);
    }
    ::close(fd);
  }
  const char* parts[] = {"\n== standalone fuzz driver: the harness failed on ", gCurrentName.c_str(),
                         "; input written to ", gArtifact.c_str(), "\n"};
  for (const char* p : parts) {
    if (::write(2, p, std::strlen(p)) < 0) break;
  }
}

void onSignal(int sig) {
  writeCurrent();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

// splitmix64: small, fast and the same everywhere (std:: distributions are not).
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

// libFuzzer dictionary: one token per line, `"text"` or `name="text"`, escapes \\ \" \xHH;
// '#' starts a comment line.
std::vector<Bytes> readDictionary(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::cerr << "standalone fuzz driver: dictionary '" << path << "' cannot be opened\n";
    std::exit(2);
  }
  std::vector<Bytes> tokens;
  int lineNo = 0;
  for (std::string line; std::getline(in, line);) {
    ++lineNo;
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto open = line.find('"');
    const auto close = line.rfind('"');
    if (open == std::string::npos || close == open) {
      std::cerr << "standalone fuzz driver: " << path << ":" << lineNo
                << ": expected a quoted token, got '" << line << "'\n";
      std::exit(2);
    }
    Bytes t;
    for (std::size_t i = open + 1; i < close; ++i) {
      if (line[i] == '\\' && i + 1 < close) {
        const char c = line[++i];
        if (c == 'x' && i + 2 < close) {
          t += static_cast<char>(std::stoi(line.substr(i + 1, 2), nullptr, 16));
          i += 2;
        } else {
          t += c;
        }
      } else {
        t += line[i];
      }
    }
    tokens.push_back(t);
  }
  return tokens;
}

Bytes readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    std::cerr << "standalone fuzz driver: '" << p.string() << "' cannot be read\n";
    std::exit(2);
  }
  std::ostringstream bytes;  // (not istreambuf_iterator: GCC 12 -Wnull-dereference false positive)
  bytes << in.rdbuf();
  return bytes.str();
}

class Mutator {
 public:
  Mutator(std::uint64_t seed, std::vector<Bytes> dict, std::size_t maxLen)
      : rng_{seed}, dict_(std::move(dict)), maxLen_(maxLen) {}

  // One to five changes stacked on `in`; `other` is the partner of a splice.
  Bytes mutate(Bytes in, const Bytes& other) {
    const std::size_t n = 1 + rng_.below(5);
    for (std::size_t i = 0; i < n; ++i) once(in, other);
    if (in.size() > maxLen_) in.resize(maxLen_);
    return in;
  }

 private:
  char randomByte() {
    // Bytes a parser cares about more often than others.
    static const char special[] = {0, '\n', ' ', ':', '-', '[', ']', '{', '}', ',', '"', '\'',
                                   '#', '&', '*', '!', '|', '>', '.', '=', '\t', '\\', '%', '@'};
    if (rng_.below(2) == 0) return special[rng_.below(sizeof special)];
    return static_cast<char>(rng_.below(256));
  }
  std::size_t span(std::size_t size) {  // a short length, sometimes a long one
    const std::size_t cap = rng_.below(8) == 0 ? std::max<std::size_t>(size, 1) : 8;
    return 1 + rng_.below(cap);
  }
  void once(Bytes& b, const Bytes& other) {
    switch (rng_.below(10)) {
      case 0:  // flip one bit
        if (!b.empty()) b[rng_.below(b.size())] ^= static_cast<char>(1u << rng_.below(8));
        break;
      case 1:  // set one byte
        if (!b.empty()) b[rng_.below(b.size())] = randomByte();
        break;
      case 2: {  // insert bytes
        const std::size_t len = span(8);
        Bytes ins;
        const char c = randomByte();
        for (std::size_t i = 0; i < len; ++i) ins += rng_.below(2) ? c : randomByte();
        b.insert(rng_.below(b.size() + 1), ins);
        break;
      }
      case 3: {  // erase a range
        if (b.empty()) break;
        const std::size_t at = rng_.below(b.size());
        b.erase(at, std::min(span(b.size()), b.size() - at));
        break;
      }
      case 4: {  // copy a part of the input over or into another place
        if (b.empty()) break;
        const std::size_t from = rng_.below(b.size());
        const Bytes part = b.substr(from, std::min(span(b.size()), b.size() - from));
        const std::size_t to = rng_.below(b.size() + 1);
        if (rng_.below(2))
          b.insert(to, part);
        else
          b.replace(to, std::min(part.size(), b.size() - to), part);
        break;
      }
      case 5: {  // splice: the head of this input, the tail of another
        const std::size_t cut = rng_.below(b.size() + 1);
        const std::size_t from = rng_.below(other.size() + 1);
        b = b.substr(0, cut) + other.substr(from);
        break;
      }
      case 6:  // insert a dictionary token
      case 7: {  // write a dictionary token over the input
        if (dict_.empty()) break;
        const Bytes& t = dict_[rng_.below(dict_.size())];
        const std::size_t at = rng_.below(b.size() + 1);
        if (rng_.below(2))
          b.insert(at, t);
        else
          b.replace(at, std::min(t.size(), b.size() - at), t);
        break;
      }
      case 8: {  // replace an ASCII number by another (signs, exponents, huge values)
        std::vector<std::size_t> digits;
        for (std::size_t i = 0; i < b.size(); ++i)
          if (b[i] >= '0' && b[i] <= '9' && (i == 0 || b[i - 1] < '0' || b[i - 1] > '9'))
            digits.push_back(i);
        if (digits.empty()) break;
        const std::size_t at = digits[rng_.below(digits.size())];
        std::size_t end = at;
        while (end < b.size() && ((b[end] >= '0' && b[end] <= '9') || b[end] == '.')) ++end;
        static const char* const numbers[] = {"0", "-1", "1e308", "-0", "nan", ".inf", "1e-320",
                                               "4294967297", "18446744073709551617", "2.5", "0x10",
                                               "9223372036854775807", "1e6", "3"};
        const Bytes with = rng_.below(3) ? std::to_string(rng_.next() % 100000)
                                         : Bytes(numbers[rng_.below(std::size(numbers))]);
        b.replace(at, end - at, with);
        break;
      }
      default: {  // bytes of the other input into this one
        if (other.empty()) break;
        const std::size_t from = rng_.below(other.size());
        b.insert(rng_.below(b.size() + 1),
                 other.substr(from, std::min(span(other.size()), other.size() - from)));
        break;
      }
    }
  }

  Rng rng_;
  std::vector<Bytes> dict_;
  std::size_t maxLen_;
};

void run(const Bytes& input, const std::string& name) {
  // An allocation of exactly the input's size, so that a sanitizer build catches any read past it.
  std::unique_ptr<std::uint8_t[]> copy(new std::uint8_t[input.size()]);
  if (!input.empty()) std::memcpy(copy.get(), input.data(), input.size());
  gCurrent = copy.get();
  gCurrentSize = input.size();
  gCurrentName = name;
  LLVMFuzzerTestOneInput(copy.get(), input.size());
  gCurrent = nullptr;
}

std::uint64_t parseCount(const std::string& arg, const std::string& value) {
  try {
    std::size_t pos = 0;
    const unsigned long long v = std::stoull(value, &pos);
    if (pos == value.size()) return v;
  } catch (const std::exception&) {
  }
  std::cerr << "standalone fuzz driver: '" << arg << "': expected a non-negative integer\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t mutations = 0, seed = 1, maxLen = 16384;
  std::string dictPath;
  gArtifact = "crash-" + fs::path(argv[0]).filename().string();
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    const std::string flag = a.substr(0, eq), value = eq == std::string::npos ? "" : a.substr(eq + 1);
    if (flag == "-mutations") {
      mutations = parseCount(a, value);
    } else if (flag == "-seed") {
      seed = parseCount(a, value);
    } else if (flag == "-max_len") {
      maxLen = parseCount(a, value);
    } else if (flag == "-dict") {
      dictPath = value;
    } else if (flag == "-artifact") {
      gArtifact = value;
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "standalone fuzz driver: unknown option '" << a
                << "'; expected -mutations=N -seed=S -dict=FILE -max_len=BYTES -artifact=PATH\n";
      return 2;
    } else if (fs::is_directory(a)) {
      std::vector<fs::path> inDir;
      for (const auto& e : fs::directory_iterator(a))
        if (e.is_regular_file()) inDir.push_back(e.path());
      std::sort(inDir.begin(), inDir.end());
      files.insert(files.end(), inDir.begin(), inDir.end());
    } else if (fs::is_regular_file(a)) {
      files.emplace_back(a);
    } else {
      std::cerr << "standalone fuzz driver: input '" << a << "' is neither a file nor a folder\n";
      return 2;
    }
  }
  if (files.empty()) {
    std::cerr << "standalone fuzz driver: no input files (expected files or folders of seeds)\n";
    return 2;
  }
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, onSignal);
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(writeCurrent);

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Bytes> seeds;
  for (const auto& f : files) {
    seeds.push_back(readFile(f));
    run(seeds.back(), f.string());
  }
  Mutator mutator(seed, dictPath.empty() ? std::vector<Bytes>{} : readDictionary(dictPath),
                  maxLen);
  Rng pick{seed ^ 0x5eedULL};
  Bytes previous;
  for (std::uint64_t m = 0; m < mutations; ++m) {
    const Bytes& other = seeds[pick.below(seeds.size())];
    Bytes base = (m > 0 && pick.below(2)) ? previous : seeds[pick.below(seeds.size())];
    previous = mutator.mutate(std::move(base), other);
    run(previous, "mutation " + std::to_string(m) + " (-seed=" + std::to_string(seed) + ")");
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ostringstream o;
  o << fs::path(argv[0]).filename().string() << ": " << files.size() << " files and " << mutations
    << " mutated inputs (-seed=" << seed << ") in " << secs << " s ("
    << static_cast<double>(files.size() + mutations) / std::max(secs, 1e-9)
    << " inputs/s), no failure\n";
  std::cout << o.str();
  return 0;
}
