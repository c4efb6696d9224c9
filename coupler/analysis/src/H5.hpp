#pragma once
// Small RAII layer over the HDF5 C API for the analysis library (internal header). Errors are
// thrown as armorflow::Error with the file name; HDF5's own error stack printing is switched off.
#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace armorflow::analysis::h5 {

// Owns one HDF5 identifier and closes it with the matching H5*close.
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  ~Id() { reset(); }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = H5I_INVALID_HID;
};

void silenceErrors();
Id createFile(const std::string& path);  // truncates
Id openFileReadOnly(const std::string& path);
Id createGroup(hid_t parent, const std::string& name);
Id openGroup(hid_t parent, const std::string& name);
bool exists(hid_t parent, const std::string& name);
bool isGroup(hid_t parent, const std::string& name);
std::vector<std::string> children(hid_t group);  // link names, sorted

// Attributes.
void writeAttr(hid_t obj, const std::string& name, const std::string& value);
void writeAttr(hid_t obj, const std::string& name, double value);
void writeAttr(hid_t obj, const std::string& name, long long value);
bool hasAttr(hid_t obj, const std::string& name);
std::vector<std::string> attributeNames(hid_t obj);
std::optional<std::string> readStringAttr(hid_t obj, const std::string& name);
// A numeric scalar (or the first element of a numeric array) attribute.
std::optional<double> readNumberAttr(hid_t obj, const std::string& name);

// Datasets. `dims` empty = [data.size()]. Each gets a "unit" attribute.
void writeDoubles(hid_t group, const std::string& name, const std::vector<double>& data,
                  const std::vector<hsize_t>& dims, const std::string& unit);
void writeInts(hid_t group, const std::string& name, const std::vector<long long>& data,
               const std::string& unit);
void writeStrings(hid_t group, const std::string& name, const std::vector<std::string>& data,
                  const std::string& unit);

struct Dataset {
  std::vector<hsize_t> dims;
  std::string unit;     // "" if the attribute is missing
  bool hasUnit = false;
  bool isString = false;
  bool isInteger = false;
};
Dataset describe(hid_t group, const std::string& name);
std::vector<double> readDoubles(hid_t group, const std::string& name);
std::vector<std::string> readStrings(hid_t group, const std::string& name);

}  // namespace armorflow::analysis::h5
