#pragma once
// Measured (flume) and simulated data as the same record kinds, so that the two can be compared
// record by record (docs/measured-data.md). All values in SI units; the file format
// (MeasuredFile.hpp) stores them with a unit attribute on every dataset.
//
// Record kinds:
//   probe velocities    one row per (case, flow step, probe): mean velocity components and/or
//                       mean speed, their fluctuations (standard deviation) and an uncertainty
//   height differences  one grid per (case, flow step): scan after the step minus the scan
//                       before, m (erosion < 0), on a stated grid spacing; NaN = no data
//   displaced counts    one row per (case, flow step, threshold in Dn50): stones displaced by
//                       more than threshold x Dn50
//   particle series     one series per (case, particle): time, position, velocity
#include <array>
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace armorflow::analysis {

using V3 = std::array<double, 3>;

inline constexpr const char* kMeasuredFormat = "armorflow-measured";
inline constexpr long long kMeasuredVersion = 1;

enum class RecordKind { ProbeVelocity, HeightDifference, DisplacedCount, ParticleSeries };
const char* kindName(RecordKind k);  // "probe_velocities", ... (the HDF5 group / CSV kind)

struct ProbeVelocity {
  std::string caseName;
  int step = 0;            // flow step, 1-based
  std::string probe;       // e.g. "030-080": 30 cm from the left wall, 80 cm above the bottom
  std::optional<double> flumeMetre;   // m, position along the flume (FM)
  V3 position{};                      // m
  std::optional<V3> meanVelocity;     // m/s, time-mean components
  std::optional<V3> velocityFluctuation;  // m/s, standard deviation of each component
  std::optional<double> meanSpeed;        // m/s, time-mean of |u|
  std::optional<double> speedFluctuation; // m/s, standard deviation of |u|
  std::optional<double> uncertainty;      // m/s, standard uncertainty of each mean value
};

struct HeightDifferenceGrid {
  std::string caseName;
  int step = 0;
  double x0 = 0, y0 = 0;   // m, first grid point; point (i, j) is (x0 + i spacing, y0 + j spacing)
  double spacing = 0;      // m
  std::size_t nx = 0, ny = 0;
  std::vector<double> values;  // m, [ny][nx] (x fastest); NaN = no data at that point
  std::optional<double> uncertainty;  // m, of each grid value
  double at(std::size_t i, std::size_t j) const { return values[j * nx + i]; }
};

struct DisplacedCount {
  std::string caseName;
  int step = 0;
  double threshold = 0;        // in units of Dn50
  long long count = 0;         // stones with |displacement| > threshold x Dn50
  std::optional<double> dn50;  // m, the Dn50 used
  std::optional<double> uncertainty;  // stones (1)
};

struct ParticleSeries {
  std::string caseName;
  std::string particle;          // name (simulated: the stone id in decimal)
  std::vector<double> time;      // s, strictly increasing
  std::vector<V3> position;      // m
  std::vector<V3> velocity;      // m/s; empty = not given
  std::optional<double> positionUncertainty;  // m
  std::optional<double> velocityUncertainty;  // m/s
};

struct MeasuredData {
  std::string source;                        // free text: where the data come from
  std::map<std::string, std::string> notes;  // further root attributes (e.g. the noise model)
  std::vector<ProbeVelocity> probes;
  std::vector<HeightDifferenceGrid> heightDifferences;
  std::vector<DisplacedCount> counts;
  std::vector<ParticleSeries> particles;

  std::vector<std::string> cases() const;  // sorted, unique
  bool empty() const {
    return probes.empty() && heightDifferences.empty() && counts.empty() && particles.empty();
  }
  // The records of one case only.
  MeasuredData only(const std::string& caseName) const;
  // Appends all records of `other`.
  void append(const MeasuredData& other);
};

// Where a value came from, for messages: e.g. "data.h5: /probe_velocities/uncertainty[3]" or
// "probes.csv:12 (column 'uncertainty [m/s]')". `row` indexes the vector of that kind.
using Locator = std::function<std::string(RecordKind kind, std::size_t row, const std::string& field)>;
// "<kind> record N (case C, step S, ...)"; used for data made in memory.
std::string describeRecord(const MeasuredData& d, RecordKind kind, std::size_t row);
Locator memoryLocator(const MeasuredData& d, const std::string& origin);

// Checks every record: names usable as HDF5 group names, steps >= 1, finite numbers, no
// negative fluctuation, count, threshold or uncertainty, no zero uncertainty, strictly
// increasing time, matching lengths, grids of the stated size, no duplicate records.
// Throws Error(ExitCode::Config) naming the place (via `where`), the value and the reason.
void validate(const MeasuredData& d, const Locator& where);

}  // namespace armorflow::analysis
