#include "armorflow/coupling/CheckpointStore.hpp"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <set>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/coupling/DurableFile.hpp"

namespace armorflow::coupling {
namespace fs = std::filesystem;

namespace {
constexpr const char* kFormat = "armorflow-checkpoints";
constexpr int kFormatVersion = 1;

std::string idFor(std::uint64_t step) {
  char b[32];
  std::snprintf(b, sizeof b, "step-%09llu", static_cast<unsigned long long>(step));
  return b;
}
}  // namespace

std::string CheckpointStore::manifestPath(const std::string& directory) {
  return (fs::path(directory) / "manifest.yaml").string();
}

CheckpointStore::CheckpointStore(std::string directory, std::size_t keep)
    : dir_(std::move(directory)), keep_(std::max<std::size_t>(1, keep)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw ioError("cannot create the checkpoint directory " + dir_ + ": " + ec.message());
  for (auto& e : readManifest(dir_))
    if (fs::is_directory(fs::path(dir_) / e.id)) entries_.push_back(std::move(e));
}

std::vector<CheckpointEntry> CheckpointStore::readManifest(const std::string& directory) {
  const std::string path = manifestPath(directory);
  std::vector<CheckpointEntry> out;
  if (!fs::exists(path)) return out;
  try {
    const YAML::Node root = YAML::LoadFile(path);
    if (!root["format"] || root["format"].as<std::string>() != kFormat)
      throw ioError(path + ": not an ArmorFlow checkpoint manifest (format is not '" +
                    std::string(kFormat) + "')");
    if (root["format_version"].as<int>() != kFormatVersion)
      throw ioError(path + ": manifest format_version " + root["format_version"].as<std::string>() +
                    ", this build reads " + std::to_string(kFormatVersion));
    for (const auto& c : root["checkpoints"]) {
      CheckpointEntry e;
      e.id = c["id"].as<std::string>();
      e.step = c["step"].as<std::uint64_t>();
      e.time = c["time"].as<double>();
      e.stage = c["stage"].as<std::string>();
      for (const auto& p : c["parts"])
        e.parts.push_back({p["name"].as<std::string>(), p["file"].as<std::string>(),
                           p["bytes"].as<std::uint64_t>(), p["crc32"].as<std::uint32_t>()});
      out.push_back(std::move(e));
    }
  } catch (const YAML::Exception& ex) {
    throw ioError(path + ": unreadable checkpoint manifest: " + ex.what());
  }
  return out;
}

void CheckpointStore::writeManifest() const {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::Comment("ArmorFlow checkpoints of this run, oldest first (docs/checkpoint.md)");
  y << YAML::BeginMap << YAML::Key << "format" << YAML::Value << kFormat << YAML::Key
    << "format_version" << YAML::Value << kFormatVersion << YAML::Key << "checkpoints"
    << YAML::Value << YAML::BeginSeq;
  for (const auto& e : entries_) {
    y << YAML::BeginMap << YAML::Key << "id" << YAML::Value << e.id << YAML::Key << "step"
      << YAML::Value << e.step << YAML::Key << "time" << YAML::Value << e.time << YAML::Key
      << "stage" << YAML::Value << e.stage << YAML::Key << "parts" << YAML::Value << YAML::BeginSeq;
    for (const auto& p : e.parts)
      y << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << p.name
        << YAML::Key << "file" << YAML::Value << p.file << YAML::Key << "bytes" << YAML::Value
        << p.bytes << YAML::Key << "crc32" << YAML::Value << p.crc32 << YAML::EndMap;
    y << YAML::EndSeq << YAML::EndMap;
  }
  y << YAML::EndSeq << YAML::EndMap;
  writeFileDurably(manifestPath(), std::string(y.c_str()) + "\n");
}

CheckpointEntry CheckpointStore::write(std::uint64_t step, double time, const std::string& stage,
                                       const std::vector<std::pair<std::string, std::string>>& parts) {
  CheckpointEntry e;
  e.id = idFor(step);
  e.step = step;
  e.time = time;
  e.stage = stage;
  const fs::path final = fs::path(dir_) / e.id;
  const fs::path tmp = fs::path(partName(final.string()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) throw ioError("cannot create " + tmp.string() + ": " + ec.message());
  for (const auto& [name, bytes] : parts) {
    const std::string file = name + ".state";
    const std::string path = (tmp / file).string();
    {
      std::FILE* f = std::fopen(path.c_str(), "wb");
      if (!f) throw ioError("cannot create " + path);
      const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
      if (std::fclose(f) != 0 || !ok)
        throw ioError("cannot write " + path + " (" + std::to_string(bytes.size()) + " bytes)");
    }
    fsyncPath(path);
    e.parts.push_back({name, file, bytes.size(), crc32Of(bytes)});
  }
  fsyncPath(tmp.string());
  // A directory of the same name not named by the manifest (left by an interrupted run): replace.
  for (auto it = entries_.begin(); it != entries_.end();)
    it = it->id == e.id ? entries_.erase(it) : it + 1;
  fs::remove_all(final, ec);
  fs::rename(tmp, final, ec);
  if (ec) throw ioError("cannot rename " + tmp.string() + " to " + final.string() + ": " + ec.message());
  fsyncPath(dir_);
  entries_.push_back(e);
  // The oldest beyond `keep` leave the manifest first, then the disk.
  std::vector<CheckpointEntry> dropped;
  while (entries_.size() > keep_) {
    dropped.push_back(entries_.front());
    entries_.erase(entries_.begin());
  }
  writeManifest();
  for (const auto& d : dropped) fs::remove_all(fs::path(dir_) / d.id, ec);
  return e;
}

void CheckpointStore::dropAfter(std::uint64_t step) {
  std::vector<CheckpointEntry> keep, dropped;
  for (auto& e : entries_) (e.step > step ? dropped : keep).push_back(std::move(e));
  entries_ = std::move(keep);
  if (!dropped.empty()) writeManifest();
  std::error_code ec;
  std::set<std::string> named;
  for (const auto& e : entries_) named.insert(e.id);
  // Directories the manifest does not name (dropped, or left by an interrupted write).
  for (const auto& d : fs::directory_iterator(dir_, ec))
    if (d.is_directory() && !named.count(d.path().filename().string())) fs::remove_all(d.path(), ec);
}

LoadedCheckpoint CheckpointStore::loadLatest(const std::string& directory) {
  const auto entries = readManifest(directory);
  if (entries.empty())
    throw ioError("no complete checkpoint in " + directory + " (" + manifestPath(directory) +
                  (fs::exists(manifestPath(directory)) ? " names none)" : " does not exist)"));
  LoadedCheckpoint out;
  for (auto it = entries.rbegin(); it != entries.rend(); ++it) {
    std::map<std::string, std::string> parts;
    std::string bad;
    for (const auto& p : it->parts) {
      const std::string path = (fs::path(directory) / it->id / p.file).string();
      if (!fs::exists(path)) {
        bad = path + " is missing";
        break;
      }
      std::string bytes = readWholeFile(path);
      if (bytes.size() != p.bytes) {
        bad = fmt() << path << " has " << bytes.size() << " bytes, the manifest records " << p.bytes;
        break;
      }
      if (crc32Of(bytes) != p.crc32) {
        bad = fmt() << path << " has CRC-32 " << crc32Of(bytes) << ", the manifest records " << p.crc32;
        break;
      }
      parts[p.name] = std::move(bytes);
    }
    if (bad.empty()) {
      out.entry = *it;
      out.parts = std::move(parts);
      return out;
    }
    out.skipped.push_back(it->id + ": " + bad);
  }
  std::string why;
  for (const auto& s : out.skipped) why += "\n  " + s;
  throw ioError("no intact checkpoint in " + directory + ":" + why);
}

}  // namespace armorflow::coupling
