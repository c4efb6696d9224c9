#pragma once
// Message translation: Message <-> multipart ZeroMQ frames. Frame 0 is the protobuf Envelope;
// every large array is one raw frame (little-endian, C order), described by an ArrayRef.
// Decoding checks everything a peer could get wrong and throws armorflow::Error naming the
// peer, the field and what was expected: protocol version, frame count, dtype, shape, size,
// consistency between arrays, and NaN/Inf in any float64 array (ExitCode::Numerical).
#include <zmq.hpp>

#include <optional>
#include <string>
#include <vector>

#include "armorflow/wire/Messages.hpp"

namespace armorflow::wire {

struct DecodeContext {
  std::string peer = "peer";            // names the sender in error messages
  std::optional<GridSpec> grid;         // when known: cell arrays are checked against it and
                                        // a NaN is reported with its cell (i, j, k)
  std::size_t maxFrames = 64;
  bool checkFinite = true;
  // Porosity and particle arrays (Advance, AdvanceReply) go to `particleFrames`, checked but
  // not copied: their frames are moved out of the decoded message's (the coupler, which only
  // forwards the DEM's state, sets it for the DEM's channel).
  bool keepParticleFrames = false;
};

std::vector<zmq::message_t> encode(const Message& m);
// The same frames from a message the caller gives up: each array's buffer becomes its frame
// without a copy (the message's arrays are left empty; ZeroMQ frees the buffers once sent).
std::vector<zmq::message_t> encode(Message&& m);
Message decode(std::vector<zmq::message_t>& frames, const DecodeContext& ctx);

// Packed-repeated alternative for large arrays (used only by bench/transport to compare the
// two encodings: the protocol itself always uses raw frames).
std::string encodePackedDoubles(const std::vector<double>& values);
std::vector<double> decodePackedDoubles(const std::string& bytes);

}  // namespace armorflow::wire
