#include "armorflow/coupling/RunOutput.hpp"

#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "armorflow/common/Error.hpp"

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

std::string dimsText(const std::vector<std::uint64_t>& d) {
  std::ostringstream s;
  for (std::size_t i = 0; i < d.size(); ++i) s << (i ? " " : "") << d[i];
  return s.str();
}

}  // namespace

RunOutput::RunOutput(std::string directory, std::string runName, const GridSpec& grid,
                     const std::string& resolvedConfig)
    : dir_(std::move(directory)), grid_(grid) {
  h5Path_ = dir_ + "/results.h5";
  xdmfPath_ = dir_ + "/results.xmf";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by us, with the file name
  hid_t f = checkId(H5Fcreate(h5Path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                    "create the file", h5Path_);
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
  check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush", h5Path_);
  H5Fclose(f);
  writeXdmf();
}

void RunOutput::setProbes(const std::vector<std::string>& names,
                          const std::vector<Vec3>& positions) {
  probeCount_ = names.size();
  hid_t f = checkId(H5Fopen(h5Path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open", h5Path_);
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
  H5Fflush(f, H5F_SCOPE_GLOBAL);
  H5Fclose(f);
}

void RunOutput::addStep(const StepRecord& r) { steps_.push_back(r); }

void RunOutput::addProbeSample(double time, const std::vector<Vec3>& velocity,
                               const std::vector<double>& pressure) {
  if (velocity.size() != probeCount_ || pressure.size() != probeCount_) return;
  probeTime_.push_back(time);
  for (const auto& v : velocity) probeVel_.insert(probeVel_.end(), {v.x(), v.y(), v.z()});
  probeP_.insert(probeP_.end(), pressure.begin(), pressure.end());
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
    appendRows(g, "cfd_iterations", col([](const StepRecord& s) { return s.cfdIterations; }), {}, "1");
    appendRows(g, "cfd_max_velocity", col([](const StepRecord& s) { return s.cfdMaxVelocity; }), {}, "m/s");
    appendRows(g, "wall_time", col([](const StepRecord& s) { return s.wallTime; }), {}, "s");
    H5Gclose(g);
    steps_.clear();
  }
  if (!probeTime_.empty() && probeCount_ > 0) {
    hid_t g = openOrCreateGroup(f, "probes");
    appendRows(g, "time", probeTime_, {}, "s");
    appendRows(g, "velocity", probeVel_, {probeCount_, 3}, "m/s");
    appendRows(g, "pressure", probeP_, {probeCount_}, "Pa");
    H5Gclose(g);
    probeTime_.clear();
    probeVel_.clear();
    probeP_.clear();
  }
}

void RunOutput::flush() {
  hid_t f = checkId(H5Fopen(h5Path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open", h5Path_);
  writeBuffers(static_cast<long>(f));
  check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush", h5Path_);
  H5Fclose(f);
}

void RunOutput::writeSnapshot(double time, std::uint64_t step, int stage,
                              const std::vector<NamedArray>& dem,
                              const std::vector<NamedArray>& cfd) {
  hid_t f = checkId(H5Fopen(h5Path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open", h5Path_);
  writeBuffers(static_cast<long>(f));
  char name[32];
  std::snprintf(name, sizeof name, "%06zu", snapshots_.size());
  SnapshotInfo info;
  info.group = std::string("/snapshots/") + name;
  info.time = time;
  info.hasFluid = false;
  hid_t snaps = H5Gopen2(f, "snapshots", H5P_DEFAULT);
  hid_t g = H5Gcreate2(snaps, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attrDoubles(g, "time", {time});
  attrInts(g, "step", {static_cast<long long>(step)});
  attrInts(g, "stage", {stage});
  auto writeSet = [&](const char* sub, const std::vector<NamedArray>& arrays) {
    hid_t sg = H5Gcreate2(g, sub, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    for (const auto& a : arrays) {
      std::vector<hsize_t> dims;
      std::vector<std::uint64_t> shown;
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
      writeArray(sg, a, dims, h5Path_);
    }
    H5Gclose(sg);
  };
  writeSet("dem", dem);
  writeSet("cfd", cfd);
  H5Gclose(g);
  H5Gclose(snaps);
  check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush", h5Path_);
  H5Fclose(f);
  snapshots_.push_back(std::move(info));
  writeXdmf();
}

void RunOutput::writeXdmf() const {
  std::ostringstream x;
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
    return dims.size() > rank && dims.back() == 3 ? "Vector" : "Scalar";
  };
  x << "  <Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : snapshots_) {
    if (!s.hasFluid) continue;
    x << "   <Grid Name=\"fluid\" GridType=\"Uniform\">\n    <Time Value=\"" << s.time << "\"/>\n"
      << "    <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << c[2] + 1 << " "
      << c[1] + 1 << " " << c[0] + 1 << "\"/>\n"
      << "    <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << "     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">"
      << grid_.origin.z() << " " << grid_.origin.y() << " " << grid_.origin.x()
      << "</DataItem>\n"
      << "     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">"
      << grid_.spacing.z() << " " << grid_.spacing.y() << " " << grid_.spacing.x()
      << "</DataItem>\n    </Geometry>\n";
    for (const auto& [name, dims] : s.fluidArrays) {
      x << "    <Attribute Name=\"" << name.substr(name.find('/') + 1) << "\" AttributeType=\""
        << attrType(dims, true) << "\" Center=\"Cell\">\n";
      items(s.group, name, dims, false);
      x << "    </Attribute>\n";
    }
    x << "   </Grid>\n";
  }
  x << "  </Grid>\n";
  auto pointGrid = [&](const char* gridName, const char* posName, std::size_t n,
                       const std::vector<std::pair<std::string, std::vector<std::uint64_t>>>& arrays,
                       const SnapshotInfo& s) {
    x << "   <Grid Name=\"" << gridName << "\" GridType=\"Uniform\">\n    <Time Value=\"" << s.time
      << "\"/>\n    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\"/>\n"
      << "    <Geometry GeometryType=\"XYZ\">\n";
    items(s.group, std::string("dem/") + posName, {n, 3}, false);
    x << "    </Geometry>\n";
    for (const auto& [name, dims] : arrays) {
      if (dims.empty() || dims[0] != n || name.find(posName) != std::string::npos) continue;
      const bool uint = name.find("id") != std::string::npos && name.find("id") + 2 == name.size();
      x << "    <Attribute Name=\"" << name.substr(name.find('/') + 1) << "\" AttributeType=\""
        << attrType(dims, false) << "\" Center=\"Node\">\n";
      items(s.group, name, dims, uint);
      x << "    </Attribute>\n";
    }
    x << "   </Grid>\n";
  };
  x << "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : snapshots_)
    if (s.particles > 0) pointGrid("particles", "position", s.particles, s.particleArrays, s);
  x << "  </Grid>\n";
  x << "  <Grid Name=\"balls\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : snapshots_)
    if (s.balls > 0) pointGrid("balls", "ball_position", s.balls, s.ballArrays, s);
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  const std::string tmp = xdmfPath_ + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << x.str();
    out.flush();
    if (!out) throw ioError("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, xdmfPath_);
}

}  // namespace armorflow::coupling
