#pragma once
// The run's checkpoints on disk (docs/checkpoint.md):
//   RUN_DIR/checkpoints/manifest.yaml           the complete checkpoints, oldest first
//   RUN_DIR/checkpoints/step-NNNNNNNNN/<part>.state   one file per part (coupler, each service)
// A checkpoint is written part by part into step-N.part/ (each file fsync'ed), the directory is
// renamed to step-N/ and flushed, and only then the manifest is replaced (write, fsync, rename,
// fsync of the directory) to name it: a checkpoint is complete when, and only when, the manifest
// names it. The oldest checkpoints beyond `keep` are removed after the manifest no longer names
// them. Every part carries its size and CRC-32 in the manifest and is verified when loaded.
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace armorflow::coupling {

struct CheckpointPart {
  std::string name;  // "coupler", "dem_service", "cfd_service"
  std::string file;  // relative to the checkpoint's directory
  std::uint64_t bytes = 0;
  std::uint32_t crc32 = 0;
};

struct CheckpointEntry {
  std::string id;          // directory name, "step-000000123"
  std::uint64_t step = 0;  // coupling steps completed
  double time = 0;         // s, simulated
  std::string stage;       // stage of the next step (for people reading the manifest)
  std::vector<CheckpointPart> parts;
};

struct LoadedCheckpoint {
  CheckpointEntry entry;
  std::map<std::string, std::string> parts;  // name -> bytes, each verified
  std::vector<std::string> skipped;           // newer entries that failed verification, why
};

class CheckpointStore {
 public:
  // Opens (creates) `directory`; existing complete checkpoints of the manifest are kept.
  CheckpointStore(std::string directory, std::size_t keep);

  // Writes one checkpoint durably and names it in the manifest; then removes the oldest
  // checkpoints beyond `keep`. Throws Error(Io) naming the file on any failure (the manifest
  // then still names only the earlier, complete checkpoints).
  CheckpointEntry write(std::uint64_t step, double time, const std::string& stage,
                        const std::vector<std::pair<std::string, std::string>>& parts);
  // Forgets (and deletes) the checkpoints after coupling step `step` (a resumed run continues
  // from an earlier one).
  void dropAfter(std::uint64_t step);

  const std::vector<CheckpointEntry>& entries() const { return entries_; }
  const std::string& directory() const { return dir_; }
  std::string manifestPath() const { return manifestPath(dir_); }

  static std::string manifestPath(const std::string& directory);
  // The manifest's entries, oldest first; an absent manifest is an empty list. Throws Error(Io)
  // naming the file and what is wrong for an unreadable one.
  static std::vector<CheckpointEntry> readManifest(const std::string& directory);
  // The newest checkpoint whose parts are all present with the recorded size and CRC-32; older
  // ones are tried when a newer one fails (the reasons are in `skipped`). Throws Error(Io)
  // naming the directory when there is none.
  static LoadedCheckpoint loadLatest(const std::string& directory);

 private:
  void writeManifest() const;
  std::string dir_;
  std::size_t keep_;
  std::vector<CheckpointEntry> entries_;
};

}  // namespace armorflow::coupling
