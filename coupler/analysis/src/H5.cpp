#include "H5.hpp"

#include <algorithm>
#include <cstring>

#include "armorflow/common/Error.hpp"

namespace armorflow::analysis::h5 {
namespace {

[[noreturn]] void fail(const std::string& what) { throw ioError("HDF5: cannot " + what); }

hid_t must(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}
void must(herr_t rc, const std::string& what) {
  if (rc < 0) fail(what);
}

herr_t collect(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}

}  // namespace

void Id::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = H5I_INVALID_HID;
}

void silenceErrors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

Id createFile(const std::string& path) {
  silenceErrors();
  return Id(must(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                 "create the file"));
}

Id openFileReadOnly(const std::string& path) {
  silenceErrors();
  return Id(must(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open the file as HDF5"));
}

Id createGroup(hid_t parent, const std::string& name) {
  return Id(must(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 "create group '" + name + "'"));
}

Id openGroup(hid_t parent, const std::string& name) {
  return Id(must(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "open group '" + name + "'"));
}

bool exists(hid_t parent, const std::string& name) {
  return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0;
}

bool isGroup(hid_t parent, const std::string& name) {
  if (!exists(parent, name)) return false;
  Id o(H5Oopen(parent, name.c_str(), H5P_DEFAULT));
  return o.valid() && H5Iget_type(o.get()) == H5I_GROUP;
}

std::vector<std::string> children(hid_t group) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  must(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, collect, &names), "list a group");
  std::sort(names.begin(), names.end());
  return names;
}

void writeAttr(hid_t obj, const std::string& name, const std::string& value) {
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), std::max<std::size_t>(1, value.size()));
  H5Tset_strpad(t.get(), H5T_STR_NULLTERM);
  Id sp(H5Screate(H5S_SCALAR));
  Id a(must(H5Acreate2(obj, name.c_str(), t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT),
            "create attribute '" + name + "'"));
  must(H5Awrite(a.get(), t.get(), value.c_str()), "write attribute '" + name + "'");
}

void writeAttr(hid_t obj, const std::string& name, double value) {
  Id sp(H5Screate(H5S_SCALAR));
  Id a(must(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, sp.get(), H5P_DEFAULT, H5P_DEFAULT),
            "create attribute '" + name + "'"));
  must(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value), "write attribute '" + name + "'");
}

void writeAttr(hid_t obj, const std::string& name, long long value) {
  Id sp(H5Screate(H5S_SCALAR));
  Id a(must(H5Acreate2(obj, name.c_str(), H5T_NATIVE_LLONG, sp.get(), H5P_DEFAULT, H5P_DEFAULT),
            "create attribute '" + name + "'"));
  must(H5Awrite(a.get(), H5T_NATIVE_LLONG, &value), "write attribute '" + name + "'");
}

bool hasAttr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

std::optional<std::string> readStringAttr(hid_t obj, const std::string& name) {
  if (!hasAttr(obj, name)) return std::nullopt;
  Id a(must(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute '" + name + "'"));
  Id t(H5Aget_type(a.get()));
  if (H5Tget_class(t.get()) != H5T_STRING) return std::nullopt;
  Id sp(H5Aget_space(a.get()));
  if (H5Sget_simple_extent_npoints(sp.get()) < 1) return std::string();
  if (H5Tis_variable_str(t.get()) > 0) {
    // Variable-length (h5py's default for str); read the first element.
    const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
    std::vector<char*> ptrs(static_cast<std::size_t>(n), nullptr);
    Id mt(H5Tcopy(H5T_C_S1));
    H5Tset_size(mt.get(), H5T_VARIABLE);
    H5Tset_cset(mt.get(), H5Tget_cset(t.get()));  // h5py writes UTF-8
    must(H5Aread(a.get(), mt.get(), ptrs.data()), "read attribute '" + name + "'");
    std::string s = ptrs[0] ? ptrs[0] : "";
    H5Dvlen_reclaim(mt.get(), sp.get(), H5P_DEFAULT, ptrs.data());
    return s;
  }
  const std::size_t size = H5Tget_size(t.get());
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp.get()));
  std::vector<char> buf(size * n + 1, '\0');
  must(H5Aread(a.get(), t.get(), buf.data()), "read attribute '" + name + "'");
  return std::string(buf.data(), strnlen(buf.data(), size));
}

herr_t collectAttr(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}

std::vector<std::string> attributeNames(hid_t obj) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  must(H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, collectAttr, &names), "list attributes");
  return names;
}

std::optional<double> readNumberAttr(hid_t obj, const std::string& name) {
  if (!hasAttr(obj, name)) return std::nullopt;
  Id a(must(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute '" + name + "'"));
  Id t(H5Aget_type(a.get()));
  const auto cls = H5Tget_class(t.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) return std::nullopt;
  Id sp(H5Aget_space(a.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
  if (n < 1) return std::nullopt;
  std::vector<double> v(static_cast<std::size_t>(n));
  must(H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()), "read attribute '" + name + "'");
  return v[0];
}

void writeDoubles(hid_t group, const std::string& name, const std::vector<double>& data,
                  const std::vector<hsize_t>& dims, const std::string& unit) {
  std::vector<hsize_t> d = dims.empty() ? std::vector<hsize_t>{data.size()} : dims;
  Id sp(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr));
  Id ds(must(H5Dcreate2(group, name.c_str(), H5T_NATIVE_DOUBLE, sp.get(), H5P_DEFAULT,
                        H5P_DEFAULT, H5P_DEFAULT),
             "create dataset '" + name + "'"));
  if (!data.empty())
    must(H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
         "write dataset '" + name + "'");
  writeAttr(ds.get(), "unit", unit);
}

void writeInts(hid_t group, const std::string& name, const std::vector<long long>& data,
               const std::string& unit) {
  hsize_t n = data.size();
  Id sp(H5Screate_simple(1, &n, nullptr));
  Id ds(must(H5Dcreate2(group, name.c_str(), H5T_NATIVE_LLONG, sp.get(), H5P_DEFAULT,
                        H5P_DEFAULT, H5P_DEFAULT),
             "create dataset '" + name + "'"));
  if (!data.empty())
    must(H5Dwrite(ds.get(), H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
         "write dataset '" + name + "'");
  writeAttr(ds.get(), "unit", unit);
}

void writeStrings(hid_t group, const std::string& name, const std::vector<std::string>& data,
                  const std::string& unit) {
  std::size_t width = 1;
  for (const auto& s : data) width = std::max(width, s.size());
  std::vector<char> buf(width * data.size(), '\0');
  for (std::size_t i = 0; i < data.size(); ++i)
    std::copy(data[i].begin(), data[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * width));
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), width);
  H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
  hsize_t n = data.size();
  Id sp(H5Screate_simple(1, &n, nullptr));
  Id ds(must(H5Dcreate2(group, name.c_str(), t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT,
                        H5P_DEFAULT),
             "create dataset '" + name + "'"));
  if (!data.empty())
    must(H5Dwrite(ds.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()),
         "write dataset '" + name + "'");
  writeAttr(ds.get(), "unit", unit);
}

Dataset describe(hid_t group, const std::string& name) {
  Id ds(must(H5Dopen2(group, name.c_str(), H5P_DEFAULT), "open dataset '" + name + "'"));
  Dataset d;
  Id sp(H5Dget_space(ds.get()));
  const int rank = H5Sget_simple_extent_ndims(sp.get());
  d.dims.resize(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(sp.get(), d.dims.data(), nullptr);
  Id t(H5Dget_type(ds.get()));
  d.isString = H5Tget_class(t.get()) == H5T_STRING;
  d.isInteger = H5Tget_class(t.get()) == H5T_INTEGER;
  if (auto u = readStringAttr(ds.get(), "unit")) {
    d.unit = *u;
    d.hasUnit = true;
  }
  return d;
}

std::vector<double> readDoubles(hid_t group, const std::string& name) {
  Id ds(must(H5Dopen2(group, name.c_str(), H5P_DEFAULT), "open dataset '" + name + "'"));
  Id sp(H5Dget_space(ds.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
  std::vector<double> v(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  if (!v.empty())
    must(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
         "read dataset '" + name + "' as numbers");
  return v;
}

std::vector<std::string> readStrings(hid_t group, const std::string& name) {
  Id ds(must(H5Dopen2(group, name.c_str(), H5P_DEFAULT), "open dataset '" + name + "'"));
  Id t(H5Dget_type(ds.get()));
  if (H5Tget_class(t.get()) != H5T_STRING) fail("read dataset '" + name + "' as text");
  Id sp(H5Dget_space(ds.get()));
  const auto n = static_cast<std::size_t>(std::max<hssize_t>(H5Sget_simple_extent_npoints(sp.get()), 0));
  std::vector<std::string> out;
  out.reserve(n);
  if (n == 0) return out;
  if (H5Tis_variable_str(t.get()) > 0) {
    std::vector<char*> ptrs(n, nullptr);
    Id mt(H5Tcopy(H5T_C_S1));
    H5Tset_size(mt.get(), H5T_VARIABLE);
    H5Tset_cset(mt.get(), H5Tget_cset(t.get()));  // h5py writes UTF-8
    must(H5Dread(ds.get(), mt.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()),
         "read dataset '" + name + "'");
    for (auto* p : ptrs) out.emplace_back(p ? p : "");
    H5Dvlen_reclaim(mt.get(), sp.get(), H5P_DEFAULT, ptrs.data());
    return out;
  }
  const std::size_t width = H5Tget_size(t.get());
  std::vector<char> buf(width * n, '\0');
  must(H5Dread(ds.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()),
       "read dataset '" + name + "'");
  for (std::size_t i = 0; i < n; ++i) {
    const char* p = buf.data() + i * width;
    out.emplace_back(p, strnlen(p, width));
  }
  return out;
}

}  // namespace armorflow::analysis::h5
