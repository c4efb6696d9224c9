#pragma once
// The byte layouts of the fuzz inputs, shared by the harnesses and the seed generator (fuzz_seeds)
// so that seeds are valid inputs.
//
// The message decoder (fuzz_codec):
//
//   byte 0        flags: bit 0 the decoder knows the run's grid (seedGrid() below);
//                        bit 1 the finite check is off (as with DecodeContext::checkFinite);
//                        bit 2 every frame starts at an odd address (the unaligned path)
//   then frames   each a 4-byte little-endian length followed by that many bytes; a length past
//                 the end of the input takes what is left. Frame 0 is the protobuf Envelope,
//                 the others are the raw array frames its ArrayRefs point at.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "armorflow/common/Config.hpp"
#include "armorflow/common/GridSpec.hpp"

namespace armorflow::fuzz {

enum Flags : std::uint8_t {
  kKnowsGrid = 1,
  kNoFiniteCheck = 2,
  kUnaligned = 4,
  kKeepParticleFrames = 8  // decoded as the coupler decodes the DEM (ParticleFrames)
};

// The grid of the seeds: 4 x 3 x 2 cells of 0.1 m.
inline GridSpec seedGrid() {
  GridSpec g;
  g.counts = {4, 3, 2};
  g.spacing = Vec3(0.1, 0.1, 0.1);
  return g;
}

// Splits `data` into frames as described above.
inline std::vector<std::string> splitFrames(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> frames;
  std::size_t pos = 0;
  while (pos < size) {
    std::uint32_t len = 0;
    for (std::size_t b = 0; b < 4; ++b)
      len |= static_cast<std::uint32_t>(pos + b < size ? data[pos + b] : 0) << (8 * b);
    pos = pos + 4 < size ? pos + 4 : size;
    const std::size_t take = len < size - pos ? len : size - pos;
    frames.emplace_back(reinterpret_cast<const char*>(data + pos), take);
    pos += take;
  }
  if (frames.empty()) frames.emplace_back();
  return frames;
}

// The inverse: flags byte plus length-prefixed frames.
inline std::string joinFrames(std::uint8_t flags, const std::vector<std::string>& frames) {
  std::string out(1, static_cast<char>(flags));
  for (const auto& f : frames) {
    const auto len = static_cast<std::uint32_t>(f.size());
    for (int b = 0; b < 4; ++b) out += static_cast<char>((len >> (8 * b)) & 0xffu);
    out += f;
  }
  return out;
}

// A configuration (fuzz_config, fuzz_run_settings): the document text, then --set overrides
// ("key=value"), each after a NUL byte. The seeds are plain config files (no NUL).
struct ConfigInput {
  std::string text;
  std::vector<std::string> overrides;
};

inline ConfigInput splitConfigInput(const std::uint8_t* data, std::size_t size) {
  ConfigInput in;
  std::string* part = &in.text;
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == 0) {
      in.overrides.emplace_back();
      part = &in.overrides.back();
    } else {
      *part += static_cast<char>(data[i]);
    }
  }
  return in;
}

// The document as `armorflow check` loads it ("fuzz.yaml" in messages), dumped once as the run
// directory's resolved config is. Throws armorflow::Error(Config) for input that is not a config.
inline config::Document loadConfigInput(const std::uint8_t* data, std::size_t size) {
  const ConfigInput in = splitConfigInput(data, size);
  config::Document doc = config::Document::fromString(in.text, "fuzz.yaml", in.overrides);
  (void)doc.dump();
  return doc;
}

}  // namespace armorflow::fuzz
