#include "armorflow/coupling/RunOutput.hpp"

#include <hdf5.h>

#include <algorithm>
#include <limits>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"
#include "armorflow/coupling/DurableFile.hpp"

namespace armorflow::coupling {
namespace {

void check(herr_t rc, const std::string& what, const std::string& file) {
  if (rc < 0) throw ioError("HDF5: cannot " + what + " in " + file);
}
hid_t checkId(hid_t id, const std::string& what, const std::string& file) {
  if (id < 0) throw ioError("HDF5: cannot " + what + " in " + file);
  return id;
}

void attrString(hid_t obj, const char* name, const std::string& value) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(1, value.size()));
  H5Tset_strpad(t, H5T_STR_NULLTERM);
  hid_t sp = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, value.c_str());
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}
void attrDoubles(hid_t obj, const char* name, const std::vector<double>& v) {
  hsize_t n = v.size();
  hid_t sp = H5Screate_simple(1, &n, nullptr);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, v.data());
  H5Aclose(a);
  H5Sclose(sp);
}
void attrInts(hid_t obj, const char* name, const std::vector<long long>& v) {
  hsize_t n = v.size();
  hid_t sp = H5Screate_simple(1, &n, nullptr);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  hid_t a = H5Acreate2(obj, name, H5T_NATIVE_LLONG, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_LLONG, v.data());
  H5Aclose(a);
  H5Sclose(sp);
}

hid_t openOrCreateGroup(hid_t parent, const std::string& name) {
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0)
    return H5Gopen2(parent, name.c_str(), H5P_DEFAULT);
  return H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
}

// Appends `rows` rows of `cols` values (row-major, inner dims `inner`) to an extendable dataset.
void appendRows(hid_t group, const std::string& name, const std::vector<double>& data,
                const std::vector<hsize_t>& inner, const std::string& unit) {
  std::size_t rowSize = 1;
  for (auto d : inner) rowSize *= d;
  if (rowSize == 0 || data.empty()) return;
  const hsize_t rows = data.size() / rowSize;
  const int rank = static_cast<int>(inner.size() + 1);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank)), maxd(dims.size()), chunk(dims.size());
  hid_t ds;
  hsize_t oldRows = 0;
  if (H5Lexists(group, name.c_str(), H5P_DEFAULT) > 0) {
    ds = H5Dopen2(group, name.c_str(), H5P_DEFAULT);
    hid_t sp = H5Dget_space(ds);
    H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
    H5Sclose(sp);
    oldRows = dims[0];
  } else {
    dims[0] = 0;
    maxd[0] = H5S_UNLIMITED;
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(1024, 65536 / rowSize));
    for (std::size_t i = 0; i < inner.size(); ++i) dims[i + 1] = maxd[i + 1] = chunk[i + 1] = inner[i];
    hid_t sp = H5Screate_simple(rank, dims.data(), maxd.data());
    hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(pl, rank, chunk.data());
    ds = H5Dcreate2(group, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
    H5Pclose(pl);
    H5Sclose(sp);
    attrString(ds, "unit", unit);
  }
  dims[0] = oldRows + rows;
  H5Dset_extent(ds, dims.data());
  hid_t fs = H5Dget_space(ds);
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = oldRows;
  count[0] = rows;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  hid_t ms = H5Screate_simple(rank, count.data(), nullptr);
  H5Dwrite(ds, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, data.data());
  H5Sclose(ms);
  H5Sclose(fs);
  H5Dclose(ds);
}

void writeArray(hid_t group, const NamedArray& a, const std::vector<hsize_t>& dims,
                const std::string& file) {
  hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const bool ids = !a.ids.empty() || (a.values.empty() && !dims.empty() && dims[0] > 0);
  hid_t type = ids ? H5T_NATIVE_UINT64 : H5T_NATIVE_DOUBLE;
  hid_t ds = checkId(H5Dcreate2(group, a.name.c_str(), type, sp, H5P_DEFAULT, H5P_DEFAULT,
                                H5P_DEFAULT),
                     "create dataset " + a.name, file);
  const void* data = ids ? static_cast<const void*>(a.ids.data()) : a.values.data();
  if (dims.empty() || dims[0] > 0) check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + a.name, file);
  attrString(ds, "unit", a.unit);
  attrString(ds, "location", a.location);
  H5Dclose(ds);
  H5Sclose(sp);
}

// /xdmf/vertices_<n>: 0 .. n-1, the connectivity of n points as n vertex cells in results.xmf.
std::string vertexIndexPath(std::size_t n) { return "/xdmf/vertices_" + std::to_string(n); }
void writeVertexIndex(hid_t file, std::size_t n, const std::string& fileName) {
  if (n == 0 || H5Lexists(file, vertexIndexPath(n).c_str(), H5P_DEFAULT) > 0) return;
  if (H5Lexists(file, "xdmf", H5P_DEFAULT) <= 0)
    H5Gclose(checkId(H5Gcreate2(file, "xdmf", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     "create group /xdmf", fileName));
  std::vector<std::uint64_t> index(n);
  for (std::size_t i = 0; i < n; ++i) index[i] = i;
  const hsize_t dims[1] = {n};
  hid_t sp = H5Screate_simple(1, dims, nullptr);
  hid_t ds = checkId(H5Dcreate2(file, vertexIndexPath(n).c_str(), H5T_NATIVE_UINT64, sp,
                                H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     "create " + vertexIndexPath(n), fileName);
  check(H5Dwrite(ds, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, index.data()),
        "write " + vertexIndexPath(n), fileName);
  attrString(ds, "unit", "1 (point index: the vertex cells of results.xmf)");
  H5Dclose(ds);
  H5Sclose(sp);
}

std::string dimsText(const std::vector<std::uint64_t>& d) {
  std::ostringstream s;
  for (std::size_t i = 0; i < d.size(); ++i) s << (i ? " " : "") << d[i];
  return s.str();
}

}  // namespace

namespace {

hid_t fileAccess() {
  // Strong close: H5Fclose closes every object of the file, so the file is complete on disk when
  // it returns (a weak close could leave it open behind a forgotten handle while we rename it).
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
  return fapl;
}

std::string snapshotName(std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu", index);
  return name;
}

std::optional<std::uint64_t> snapshotIndex(const std::string& name) {
  if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  return std::stoull(name);
}

std::vector<std::string> linkNames(hid_t group) {
  std::vector<std::string> names;
  H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

std::string readStringAttr(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return {};
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  hid_t t = H5Aget_type(a);
  std::string v(H5Tget_size(t), '\0');
  H5Aread(a, t, v.data());
  H5Tclose(t);
  H5Aclose(a);
  return std::string(v.c_str());
}

std::vector<std::uint64_t> datasetDims(hid_t ds) {
  hid_t sp = H5Dget_space(ds);
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(0, H5Sget_simple_extent_ndims(sp))));
  H5Sget_simple_extent_dims(sp, d.data(), nullptr);
  H5Sclose(sp);
  return std::vector<std::uint64_t>(d.begin(), d.end());
}

}  // namespace

RunOutput::RunOutput(std::string directory, std::string runName, const GridSpec& grid,
                     const std::string& resolvedConfig)
    : dir_(std::move(directory)), grid_(grid) {
  h5Path_ = dir_ + "/results.h5";
  xdmfPath_ = dir_ + "/results.xmf";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by us, with the file name
  std::error_code ec;
  std::filesystem::create_directories(dir_ + "/snapshots", ec);
  if (ec) throw ioError("cannot create " + dir_ + "/snapshots: " + ec.message());
  removeTemporaries();
  for (const auto& e : std::filesystem::directory_iterator(dir_ + "/snapshots", ec))
    if (e.path().extension() == ".h5") std::filesystem::remove(e.path(), ec);  // a previous run's
  const std::string tmp = partName(h5Path_);
  const hid_t fapl = fileAccess();
  hid_t f = checkId(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), "create the file", tmp);
  H5Pclose(fapl);
  attrString(f, "format", "armorflow-results");
  attrInts(f, "format_version", {1});
  attrString(f, "run_name", runName);
  attrString(f, "config", resolvedConfig);
  hid_t g = H5Gcreate2(f, "grid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attrDoubles(g, "origin", {grid.origin.x(), grid.origin.y(), grid.origin.z()});
  attrDoubles(g, "spacing", {grid.spacing.x(), grid.spacing.y(), grid.spacing.z()});
  attrInts(g, "counts", {grid.counts[0], grid.counts[1], grid.counts[2]});
  attrString(g, "unit", "m");
  attrString(g, "index_order", "cell (i,j,k) stored at [k][j][i]; x fastest");
  H5Gclose(g);
  H5Gclose(H5Gcreate2(f, "series", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Gclose(H5Gcreate2(f, "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  check(H5Fclose(f), "close", tmp);
  commitFile(tmp, h5Path_);
  writeXdmf();
}

RunOutput::RunOutput(std::string directory, const GridSpec& grid, const OutputPosition& keep)
    : dir_(std::move(directory)), grid_(grid) {
  h5Path_ = dir_ + "/results.h5";
  xdmfPath_ = dir_ + "/results.xmf";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  removeTemporaries();
  if (!std::filesystem::exists(h5Path_)) throw ioError("cannot resume: " + h5Path_ + " does not exist");
  update([&](long id) {
    const hid_t f = static_cast<hid_t>(id);
    // Rows written after the checkpoint go; a file with fewer rows than it records is refused.
    auto truncate = [&](const char* groupName, std::uint64_t rows) {
      if (H5Lexists(f, groupName, H5P_DEFAULT) <= 0) {
        if (rows > 0) throw ioError(fmt() << h5Path_ << " has no /" << groupName << ", the checkpoint records " << rows << " rows");
        return;
      }
      hid_t g = H5Gopen2(f, groupName, H5P_DEFAULT);
      for (const auto& name : linkNames(g)) {
        hid_t ds = H5Oopen(g, name.c_str(), H5P_DEFAULT);
        if (ds < 0) continue;
        if (H5Iget_type(ds) != H5I_DATASET) {
          H5Oclose(ds);
          continue;
        }
        auto dims = datasetDims(ds);
        if (name == "position" && std::string(groupName) == "probes") {  // fixed: one row per probe
          probeCount_ = dims.empty() ? 0 : dims[0];
          H5Dclose(ds);
          continue;
        }
        if (dims.empty() || dims[0] < rows) {
          H5Dclose(ds);
          H5Gclose(g);
          throw ioError(fmt() << h5Path_ << ": /" << groupName << "/" << name << " has "
                              << (dims.empty() ? 0 : dims[0]) << " rows, the checkpoint records "
                              << rows << " (the file is older than the checkpoint)");
        }
        if (dims[0] > rows) {
          std::vector<hsize_t> d(dims.begin(), dims.end());
          d[0] = rows;
          check(H5Dset_extent(ds, d.data()), "truncate /" + std::string(groupName) + "/" + name, h5Path_);
        }
        H5Dclose(ds);
      }
      H5Gclose(g);
    };
    truncate("series", keep.seriesRows);
    truncate("probes", keep.probeRows);
    probeKWritten_ = probeKSeen_ = H5Lexists(f, "probes/k", H5P_DEFAULT) > 0;
    seriesRows_ = keep.seriesRows;
    probeRows_ = keep.probeRows;
    hid_t snaps = H5Gopen2(f, "snapshots", H5P_DEFAULT);
    const auto names = linkNames(snaps);
    for (std::size_t i = 0; i < keep.snapshots; ++i) {
      const std::string name = snapshotName(i);
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        H5Gclose(snaps);
        throw ioError(fmt() << h5Path_ << " has no /snapshots/" << name << ", the checkpoint records "
                            << keep.snapshots << " snapshots");
      }
      // Rebuild the XDMF entry from the snapshot file.
      Layout info;
      double time = 0;
      hid_t g = checkId(H5Gopen2(snaps, name.c_str(), H5P_DEFAULT), "open /snapshots/" + name + " (snapshots/" + name + ".h5)", h5Path_);
      {
        hid_t a = H5Aopen(g, "time", H5P_DEFAULT);
        double t = 0;
        H5Aread(a, H5T_NATIVE_DOUBLE, &t);
        H5Aclose(a);
        time = t;
      }
      for (const char* sub : {"dem", "cfd"}) {
        if (H5Lexists(g, sub, H5P_DEFAULT) <= 0) continue;
        hid_t sg = H5Gopen2(g, sub, H5P_DEFAULT);
        for (const auto& dsName : linkNames(sg)) {
          hid_t ds = H5Dopen2(sg, dsName.c_str(), H5P_DEFAULT);
          const auto dims = datasetDims(ds);
          const std::string location = readStringAttr(ds, "location");
          H5Dclose(ds);
          const std::string full = std::string(sub) + "/" + dsName;
          if (location == "cell" && dims.size() >= 3) {
            info.hasFluid = true;
            info.fluidArrays.push_back({full, dims});
          } else {
            auto& list = location == "ball" ? info.ballArrays : info.particleArrays;
            list.push_back({full, dims});
            if (location == "ball" && dsName == "ball_position" && !dims.empty()) info.balls = dims[0];
            if (location == "particle" && dsName == "position" && !dims.empty()) info.particles = dims[0];
          }
        }
        H5Gclose(sg);
      }
      H5Gclose(g);
      addSnapshot(time, std::move(info));
    }
    for (const auto& name : names)
      if (snapshotIndex(name).value_or(0) >= keep.snapshots) H5Ldelete(snaps, name.c_str(), H5P_DEFAULT);
    H5Gclose(snaps);
  });
  // Snapshot files after the checkpoint (linked or not yet linked when the run stopped).
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir_ + "/snapshots", ec))
    if (e.path().extension() == ".h5" && snapshotIndex(e.path().stem().string()).value_or(0) >= keep.snapshots)
      std::filesystem::remove(e.path(), ec);
  writeXdmf();
}

void RunOutput::removeTemporaries() const {
  std::error_code ec;
  for (const std::string& d : {dir_, dir_ + "/snapshots"})
    for (const auto& e : std::filesystem::directory_iterator(d, ec))
      if (e.path().extension() == ".part") std::filesystem::remove(e.path(), ec);
}

void RunOutput::update(const std::function<void(long)>& body) {
  const std::string tmp = partName(h5Path_);
  std::error_code ec;
  std::filesystem::copy_file(h5Path_, tmp, std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) throw ioError("cannot copy " + h5Path_ + " to " + tmp + ": " + ec.message());
  const hid_t fapl = fileAccess();
  const hid_t f = H5Fopen(tmp.c_str(), H5F_ACC_RDWR, fapl);
  H5Pclose(fapl);
  checkId(f, "open", tmp);
  try {
    body(static_cast<long>(f));
  } catch (...) {
    H5Fclose(f);
    std::filesystem::remove(tmp, ec);
    throw;
  }
  check(H5Fclose(f), "close", tmp);
  commitFile(tmp, h5Path_);
}

void RunOutput::setProbes(const std::vector<std::string>& names,
                          const std::vector<Vec3>& positions) {
  probeCount_ = names.size();
  update([&](long id) {
    const hid_t f = static_cast<hid_t>(id);
    hid_t g = openOrCreateGroup(f, "probes");
    std::string joined;
    for (std::size_t i = 0; i < names.size(); ++i) joined += (i ? "," : "") + names[i];
    attrString(g, "names", joined);
    std::vector<double> pos;
    for (const auto& p : positions) pos.insert(pos.end(), {p.x(), p.y(), p.z()});
    if (!pos.empty()) {
      NamedArray a{"position", "m", "probe", {positions.size(), 3}, pos, {}};
      if (H5Lexists(g, "position", H5P_DEFAULT) <= 0)
        writeArray(g, a, {positions.size(), 3}, h5Path_);
    }
    H5Gclose(g);
  });
}

void RunOutput::addStep(const StepRecord& r) { steps_.push_back(r); }

void RunOutput::addProbeSample(double time, const std::vector<Vec3>& velocity,
                               const std::vector<double>& pressure, const std::vector<double>& k) {
  if (probeCount_ == 0 || velocity.size() != probeCount_ || pressure.size() != probeCount_) return;
  probeTime_.push_back(time);
  for (const auto& v : velocity) probeVel_.insert(probeVel_.end(), {v.x(), v.y(), v.z()});
  probeP_.insert(probeP_.end(), pressure.begin(), pressure.end());
  if (k.size() == probeCount_) {
    probeK_.insert(probeK_.end(), k.begin(), k.end());
    probeKSeen_ = true;
  } else {
    probeK_.insert(probeK_.end(), probeCount_, std::numeric_limits<double>::quiet_NaN());
  }
}

void RunOutput::writeBuffers(long fileIdLong) {
  const hid_t f = static_cast<hid_t>(fileIdLong);
  if (!steps_.empty()) {
    hid_t g = H5Gopen2(f, "series", H5P_DEFAULT);
    auto col = [&](auto get) {
      std::vector<double> v;
      v.reserve(steps_.size());
      for (const auto& s : steps_) v.push_back(get(s));
      return v;
    };
    appendRows(g, "time", col([](const StepRecord& s) { return s.time; }), {}, "s");
    appendRows(g, "step", col([](const StepRecord& s) { return static_cast<double>(s.step); }), {}, "1");
    appendRows(g, "stage", col([](const StepRecord& s) { return static_cast<double>(s.stage); }), {},
               "1 (1 pre-flow, 2 one-way, 3 two-way, 4 settle)");
    appendRows(g, "inlet_velocity", col([](const StepRecord& s) { return s.inletVelocity; }), {}, "m/s");
    appendRows(g, "dem_kinetic_energy", col([](const StepRecord& s) { return s.demKineticEnergy; }), {}, "J");
    appendRows(g, "cfd_residual", col([](const StepRecord& s) { return s.cfdResidual; }), {}, "1");
    appendRows(g, "cfd_momentum_residual",
               col([](const StepRecord& s) { return s.cfdMomentumResidual; }), {}, "1");
    appendRows(g, "cfd_iterations", col([](const StepRecord& s) { return s.cfdIterations; }), {}, "1");
    appendRows(g, "cfd_max_velocity", col([](const StepRecord& s) { return s.cfdMaxVelocity; }), {}, "m/s");
    appendRows(g, "wall_time", col([](const StepRecord& s) { return s.wallTime; }), {}, "s");
    // Timing columns added later: a run resumed from an older file gets NaN rows before them.
    auto timing = [&](const char* name, std::vector<double> v) {
      if (seriesRows_ > 0 && H5Lexists(g, name, H5P_DEFAULT) <= 0)
        appendRows(g, name,
                   std::vector<double>(seriesRows_, std::numeric_limits<double>::quiet_NaN()), {},
                   "s");
      appendRows(g, name, v, {}, "s");
    };
    timing("dem_compute_wall_time", col([](const StepRecord& s) { return s.demComputeWallTime; }));
    timing("cfd_compute_wall_time", col([](const StepRecord& s) { return s.cfdComputeWallTime; }));
    timing("exchange_wall_time", col([](const StepRecord& s) { return s.exchangeWallTime; }));
    H5Gclose(g);
    seriesRows_ += steps_.size();
    steps_.clear();
  }
  if (!probeTime_.empty() && probeCount_ > 0) {
    hid_t g = openOrCreateGroup(f, "probes");
    appendRows(g, "time", probeTime_, {}, "s");
    appendRows(g, "velocity", probeVel_, {probeCount_, 3}, "m/s");
    appendRows(g, "pressure", probeP_, {probeCount_}, "Pa");
    if (probeKSeen_) {
      if (!probeKWritten_ && probeRows_ > 0)  // rows before k appeared: NaN, rows stay aligned
        appendRows(g, "k",
                   std::vector<double>(probeRows_ * probeCount_,
                                       std::numeric_limits<double>::quiet_NaN()),
                   {probeCount_}, "m^2/s^2");
      appendRows(g, "k", probeK_, {probeCount_}, "m^2/s^2");
      probeKWritten_ = true;
    }
    H5Gclose(g);
    probeRows_ += probeTime_.size();
    probeTime_.clear();
    probeVel_.clear();
    probeP_.clear();
    probeK_.clear();
  }
}

void RunOutput::flush() {
  if (steps_.empty() && probeTime_.empty()) return;
  update([&](long f) { writeBuffers(f); });
}

void RunOutput::writeSnapshot(double time, std::uint64_t step, int stage,
                              const std::vector<NamedArray>& dem,
                              const std::vector<NamedArray>& cfd) {
  const std::string name = snapshotName(snapshots_.size());
  const std::string file = dir_ + "/snapshots/" + name + ".h5";
  Layout info;
  // 1. The snapshot, in a file of its own, written once.
  {
    const std::string tmp = partName(file);
    const hid_t fapl = fileAccess();
    hid_t g = checkId(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), "create the file", tmp);
    H5Pclose(fapl);
    attrDoubles(g, "time", {time});
    attrInts(g, "step", {static_cast<long long>(step)});
    attrInts(g, "stage", {stage});
    auto writeSet = [&](const char* sub, const std::vector<NamedArray>& arrays) {
      hid_t sg = H5Gcreate2(g, sub, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      for (const auto& a : arrays) {
        std::vector<hsize_t> dims;
        const std::uint64_t cols = a.shape.size() > 1 ? a.shape[1] : 1;
        if (a.location == "cell" && !a.shape.empty() && a.shape[0] == grid_.cellCount()) {
          dims = {static_cast<hsize_t>(grid_.counts[2]), static_cast<hsize_t>(grid_.counts[1]),
                  static_cast<hsize_t>(grid_.counts[0])};
          if (cols > 1) dims.push_back(cols);
          info.hasFluid = true;
          info.fluidArrays.push_back({std::string(sub) + "/" + a.name,
                                      std::vector<std::uint64_t>(dims.begin(), dims.end())});
        } else {
          for (auto s : a.shape) dims.push_back(s);
          auto& list = a.location == "ball" ? info.ballArrays : info.particleArrays;
          list.push_back({std::string(sub) + "/" + a.name, a.shape});
          if (a.location == "ball" && a.name == "ball_position") info.balls = a.shape[0];
          if (a.location == "particle" && a.name == "position") info.particles = a.shape[0];
        }
        writeArray(sg, a, dims, tmp);
      }
      H5Gclose(sg);
    };
    writeSet("dem", dem);
    writeSet("cfd", cfd);
    check(H5Fclose(g), "close", tmp);
    commitFile(tmp, file);
  }
  // 2. results.h5: the buffered series and the link to the snapshot, in one replacement.
  update([&](long id) {
    writeBuffers(id);
    const hid_t f = static_cast<hid_t>(id);
    writeVertexIndex(f, info.particles, h5Path_);  // for results.xmf
    writeVertexIndex(f, info.balls, h5Path_);
    hid_t snaps = H5Gopen2(f, "snapshots", H5P_DEFAULT);
    if (H5Lexists(snaps, name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(snaps, name.c_str(), H5P_DEFAULT);
    const std::string target = "snapshots/" + name + ".h5";
    const herr_t rc = H5Lcreate_external(target.c_str(), "/", snaps, name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(snaps);
    check(rc, "link /snapshots/" + name + " to " + target, h5Path_);
  });
  addSnapshot(time, std::move(info));
  writeXdmf();
}

void RunOutput::addSnapshot(double time, Layout layout) {
  auto it = std::find(layouts_.rbegin(), layouts_.rend(), layout);
  if (it == layouts_.rend()) {
    layouts_.push_back(std::move(layout));
    it = layouts_.rbegin();
  }
  snapshots_.push_back({time, static_cast<std::uint32_t>(layouts_.rend() - it - 1)});
}

void RunOutput::writeXdmf() const {
  // Written straight to the file: the index grows with every output interval, and a copy of it
  // in memory would raise the coupler's heap by about three times its size each time.
  const std::string tmp = partName(xdmfPath_);
  std::ofstream x(tmp, std::ios::binary | std::ios::trunc);
  if (!x) throw ioError("cannot create " + tmp + ": " + std::strerror(errno));
  x << std::setprecision(17);  // times and grid geometry exactly as in results.h5
  const auto& c = grid_.counts;
  x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"3.0\">\n <Domain>\n";
  auto items = [&](const std::string& group, const std::string& name,
                   const std::vector<std::uint64_t>& dims, bool uint) {
    x << "      <DataItem Dimensions=\"" << dimsText(dims) << "\" NumberType=\""
      << (uint ? "UInt\" Precision=\"8\"" : "Float\" Precision=\"8\"")
      << " Format=\"HDF\">results.h5:" << group << "/" << name << "</DataItem>\n";
  };
  auto attrType = [](const std::vector<std::uint64_t>& dims, bool cell) {
    const std::size_t rank = cell ? 3 : 1;
    if (dims.size() <= rank) return "Scalar";
    return dims.back() == 3 ? "Vector" : "Matrix";  // Matrix: n components (the quaternion)
  };
  x << "  <Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < snapshots_.size(); ++i) {
    const Layout& s = layouts_[snapshots_[i].layout];
    if (!s.hasFluid) continue;
    const std::string group = "/snapshots/" + snapshotName(i);
    x << "   <Grid Name=\"fluid\" GridType=\"Uniform\">\n    <Time Value=\"" << snapshots_[i].time
      << "\"/>\n"
      << "    <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << c[2] + 1 << " "
      << c[1] + 1 << " " << c[0] + 1 << "\"/>\n"
      << "    <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << "     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">"
      << grid_.origin.z() << " " << grid_.origin.y() << " " << grid_.origin.x()
      << "</DataItem>\n"
      << "     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">"
      << grid_.spacing.z() << " " << grid_.spacing.y() << " " << grid_.spacing.x()
      << "</DataItem>\n    </Geometry>\n";
    // Names as in the solver groups; one that both solvers write (porosity) is qualified by
    // the solver ("dem_porosity", "cfd_porosity"), else ParaView shows only one of them.
    std::map<std::string, int> uses;
    for (const auto& a : s.fluidArrays) ++uses[a.first.substr(a.first.find('/') + 1)];
    for (const auto& [name, dims] : s.fluidArrays) {
      std::string label = name.substr(name.find('/') + 1);
      if (uses[label] > 1) label = name.substr(0, name.find('/')) + "_" + label;
      x << "    <Attribute Name=\"" << label << "\" AttributeType=\""
        << attrType(dims, true) << "\" Center=\"Cell\">\n";
      items(group, name, dims, false);
      x << "    </Attribute>\n";
    }
    x << "   </Grid>\n";
  }
  x << "  </Grid>\n";
  auto pointGrid = [&](const char* gridName, const char* posName, std::size_t n,
                       const std::vector<std::pair<std::string, std::vector<std::uint64_t>>>& arrays,
                       double time, const std::string& group) {
    x << "   <Grid Name=\"" << gridName << "\" GridType=\"Uniform\">\n    <Time Value=\"" << time
      << "\"/>\n    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
      << "\" NodesPerElement=\"1\">\n";
    // One vertex cell per point: the Xdmf3 reader makes no cells without the connectivity.
    x << "      <DataItem Dimensions=\"" << n << "\" NumberType=\"UInt\" Precision=\"8\" "
      << "Format=\"HDF\">results.h5:" << vertexIndexPath(n) << "</DataItem>\n"
      << "    </Topology>\n    <Geometry GeometryType=\"XYZ\">\n";
    items(group, std::string("dem/") + posName, {n, 3}, false);
    x << "    </Geometry>\n";
    for (const auto& [name, dims] : arrays) {
      if (dims.empty() || dims[0] != n || name.find(posName) != std::string::npos) continue;
      const bool uint = name.find("id") != std::string::npos && name.find("id") + 2 == name.size();
      x << "    <Attribute Name=\"" << name.substr(name.find('/') + 1) << "\" AttributeType=\""
        << attrType(dims, false) << "\" Center=\"Node\">\n";
      items(group, name, dims, uint);
      x << "    </Attribute>\n";
    }
    x << "   </Grid>\n";
  };
  x << "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < snapshots_.size(); ++i) {
    const Layout& s = layouts_[snapshots_[i].layout];
    if (s.particles > 0)
      pointGrid("particles", "position", s.particles, s.particleArrays, snapshots_[i].time,
                "/snapshots/" + snapshotName(i));
  }
  x << "  </Grid>\n";
  x << "  <Grid Name=\"balls\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < snapshots_.size(); ++i) {
    const Layout& s = layouts_[snapshots_[i].layout];
    if (s.balls > 0)
      pointGrid("balls", "ball_position", s.balls, s.ballArrays, snapshots_[i].time,
                "/snapshots/" + snapshotName(i));
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  x.close();
  if (!x) throw ioError("cannot write " + tmp + ": " + std::strerror(errno));
  commitFile(tmp, xdmfPath_);
}

}  // namespace armorflow::coupling
