#include "armorflow/analysis/Diagnosis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <ostream>
#include <set>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "DiagnosisPattern.hpp"
#include "armorflow/analysis/Calibration.hpp"
#include "armorflow/analysis/ParameterSpace.hpp"
#include "armorflow/analysis/RunCache.hpp"
#include "armorflow/analysis/SimulatedRecords.hpp"
#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::analysis {
namespace fs = std::filesystem;
namespace {

// Debian's HDF5 is built without thread safety: every extraction and comparison holds this.
std::mutex g_hdf5;

constexpr double kInsensitive = 0.1;  // largest record change over the bounds, in sigma

std::string fmt(double v, int prec = 6) {
  std::ostringstream o;
  o.precision(prec);
  o << v;
  return o.str();
}

// " m/s", or nothing for a dimensionless "-".
std::string unitSuffix(const std::string& u) {
  return u.empty() || u == "-" || u == "1" ? "" : " " + u;
}

RecordKind kindOf(Quantity q) {
  switch (q) {
    case Quantity::MeanSpeed:
    case Quantity::MeanVelocity:
    case Quantity::SpeedFluctuation:
    case Quantity::VelocityFluctuation:
      return RecordKind::ProbeVelocity;
    case Quantity::DisplacedCount:
      return RecordKind::DisplacedCount;
    case Quantity::HeightDifference:
      return RecordKind::HeightDifference;
    case Quantity::ParticlePosition:
    case Quantity::ParticleVelocity:
      return RecordKind::ParticleSeries;
  }
  return RecordKind::ProbeVelocity;
}

struct Evaluation {
  bool ok = false;
  std::vector<double> predicted;
  std::string failure;
  CachedRun run;
};

// Everything the steps share.
class Diagnoser {
 public:
  Diagnoser(const config::Document& base, const MeasuredData& measured, const DiagnosisOptions& o,
            ModelRunner& runner, std::ostream* log, const std::atomic<bool>* stop)
      : base_(base),
        o_(o),
        runner_(runner),
        cache_(runner, o.cacheDir.empty() ? (fs::path(o.outDir) / "runs").string() : o.cacheDir,
               o.buildIdentity),
        log_(log),
        stop_(stop) {
    used_ = recordsFor(measured.only(o.caseName), o.fit);
    eo_ = optionsLike(used_, o.caseName);
    co_.defaultUncertainties = true;
  }

  DiagnosisResult run();

 private:
  void say(const std::string& line) {
    if (!log_) return;
    std::lock_guard<std::mutex> l(logMutex_);
    *log_ << line << std::endl;
  }
  bool stopped() const { return stop_ && *stop_; }
  bool wanted(const Residual& r) const {
    return std::find(o_.fit.begin(), o_.fit.end(), r.quantity) != o_.fit.end() && r.uncertainty &&
           *r.uncertainty > 0;
  }
  Evaluation evaluate(const config::Document& doc, const std::string& label);
  void defineRecords(const Evaluation& baseline);
  std::vector<double> instrumentPrediction(const Candidate& c, double b) const;
  void screen(CandidateResult& cr, std::vector<double>& xs, std::vector<std::vector<double>>& ys);
  void fit(CandidateResult& cr, std::vector<double>& xs, std::vector<std::vector<double>>& ys);
  void score(CandidateResult& cr, const std::vector<double>& xs,
             const std::vector<std::vector<double>>& ys);
  void decide();
  void extend();
  template <class F>
  void parallel(std::size_t n, F&& f);
  double sensitivity(const std::vector<double>& a, const std::vector<double>& b,
                     double scale) const;
  double adequacy(const std::vector<double>& predicted, int k) const;
  double threshold(int dof) const {
    return chiSquareQuantile(1.0 - o_.alpha / std::max(1, res_.tested), static_cast<double>(dof));
  }

  const config::Document& base_;
  const DiagnosisOptions& o_;
  ModelRunner& runner_;
  RunCache cache_;
  std::ostream* log_;
  const std::atomic<bool>* stop_;
  std::mutex logMutex_;
  MeasuredData used_;
  ExtractOptions eo_;
  CompareOptions co_;
  std::unordered_map<std::string, std::size_t> index_;
  DiagnosisResult res_;
};

template <class F>
void Diagnoser::parallel(std::size_t n, F&& f) {
  const std::size_t jobs = static_cast<std::size_t>(std::max(1, o_.jobs));
  if (jobs == 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::mutex m;
  std::size_t next = 0;
  std::exception_ptr error;
  auto worker = [&] {
    while (true) {
      std::size_t i;
      {
        std::lock_guard<std::mutex> l(m);
        if (next >= n || error) return;
        i = next++;
      }
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> l(m);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < std::min(jobs, n); ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

Evaluation Diagnoser::evaluate(const config::Document& doc, const std::string& label) {
  Evaluation e;
  if (stopped()) {
    e.failure = "interrupted";
    return e;
  }
  e.run = cache_.run(doc, label);
  const ModelRun& r = e.run.run;
  if (r.exitCode != 0) {
    e.failure = "run failed (exit " + std::to_string(r.exitCode) + "): " + r.message + " (see " +
                r.dir + "/run.log)";
    say("  run " + label + ": " + e.failure);
    return e;
  }
  Comparison c;
  try {
    std::lock_guard<std::mutex> l(g_hdf5);
    const MeasuredData sim = extractSimulated(r.dir, eo_);
    c = compare(used_, sim, co_);
  } catch (const Error& x) {
    e.failure = x.what();
    return e;
  }
  if (index_.empty()) {  // the baseline: it defines the records
    e.ok = true;
    e.predicted.clear();
    for (const auto& x : c.residuals)
      if (wanted(x)) e.predicted.push_back(x.simulated);
    res_.records.clear();
    for (const auto& x : c.residuals)
      if (wanted(x)) res_.records.push_back(x);
    if (!c.unmatched.empty()) {
      e.ok = false;
      e.failure = std::to_string(c.unmatched.size()) +
                  " measured record(s) without a simulated counterpart in the baseline run, e.g. " +
                  c.unmatched.front();
    }
    return e;
  }
  e.predicted.assign(index_.size(), std::nan(""));
  std::size_t matched = 0;
  for (const auto& x : c.residuals) {
    if (!wanted(x)) continue;
    const auto it = index_.find(x.record);
    if (it == index_.end()) continue;
    e.predicted[it->second] = x.simulated;
    ++matched;
  }
  if (matched < index_.size()) {
    std::size_t first = 0;
    while (first < e.predicted.size() && !std::isnan(e.predicted[first])) ++first;
    const Residual& miss = res_.records[first];
    std::ostringstream f;
    f << index_.size() - matched << " record(s) without a simulated counterpart, e.g. "
      << miss.record;
    if (miss.time)
      f << " (a particle sample outside the run's time span: the candidate changes the coupling "
           "interval, "
           "which follows the particles' relaxation time; set coupling.interval in the config)";
    e.failure = f.str();
    return e;
  }
  for (double v : e.predicted)
    if (!std::isfinite(v)) {
      e.failure = "a simulated value is not finite";
      return e;
    }
  e.ok = true;
  std::ostringstream l;
  l.precision(6);
  l << "  run " << label << ": chi2 " << chiSquare(res_.set, e.predicted) << "  ("
    << (e.run.reused ? std::string("cached") : fmt(r.wallSeconds, 3) + " s") << ")";
  say(l.str());
  return e;
}

void Diagnoser::defineRecords(const Evaluation& baseline) {
  auto& rs = res_.records;
  res_.baseline = baseline.predicted;
  index_.clear();
  for (std::size_t i = 0; i < rs.size(); ++i) {
    if (!index_.emplace(rs[i].record, i).second)
      throw Error(ExitCode::Internal, "diagnose: record name '" + rs[i].record + "' is not unique");
  }
  // Groups: a probe record (all its components), the counts or grid of a step, a time block of
  // a particle series.
  std::map<std::string, std::pair<double, double>> span;
  for (const auto& r : rs)
    if (r.time) {
      auto [it, fresh] = span.emplace(r.location, std::make_pair(*r.time, *r.time));
      if (!fresh) {
        it->second.first = std::min(it->second.first, *r.time);
        it->second.second = std::max(it->second.second, *r.time);
      }
    }
  std::map<std::string, int> groupIndex;
  std::vector<int> group(rs.size());
  res_.groupOf.assign(rs.size(), "");
  for (std::size_t i = 0; i < rs.size(); ++i) {
    const Residual& r = rs[i];
    std::string g;
    switch (kindOf(r.quantity)) {
      case RecordKind::ProbeVelocity:
        g = "probe " + r.location + " step " + std::to_string(r.step);
        break;
      case RecordKind::DisplacedCount:
        g = "counts step " + std::to_string(r.step);
        break;
      case RecordKind::HeightDifference:
        g = "grid step " + std::to_string(r.step);
        break;
      case RecordKind::ParticleSeries: {
        const auto [t0, t1] = span.at(r.location);
        const int blocks = std::max(1, o_.timeBlocks);
        int b = t1 > t0 ? static_cast<int>(std::floor(blocks * (*r.time - t0) / (t1 - t0))) : 0;
        b = std::clamp(b, 0, blocks - 1);
        g = "particle " + r.location + " block " + std::to_string(b + 1) + "/" +
            std::to_string(blocks);
        break;
      }
    }
    const auto it = groupIndex.emplace(g, static_cast<int>(groupIndex.size())).first;
    group[i] = it->second;
    res_.groupOf[i] = g;
  }
  int groups = static_cast<int>(groupIndex.size());
  if (groups < 2) {  // one group: every record is its own
    for (std::size_t i = 0; i < rs.size(); ++i) {
      group[i] = static_cast<int>(i);
      res_.groupOf[i] = "record " + std::to_string(i);
    }
    groups = static_cast<int>(rs.size());
  }
  // Particle samples that the comparison left out (outside the simulated time span).
  std::size_t samples = 0;
  for (const auto& series : used_.particles) samples += series.time.size();
  std::set<std::pair<std::string, double>> compared;
  for (const auto& r : rs)
    if (r.time) compared.insert({r.location, *r.time});
  res_.skippedSamples = samples > compared.size() ? samples - compared.size() : 0;
  const int folds = std::min(std::max(2, o_.folds), groups);
  res_.set.measured.clear();
  res_.set.sigma.clear();
  res_.set.fold.clear();
  for (std::size_t i = 0; i < rs.size(); ++i) {
    res_.set.measured.push_back(rs[i].measured);
    res_.set.sigma.push_back(*rs[i].uncertainty);
    res_.set.fold.push_back(group[i] % folds);
  }
  res_.set.folds = folds;
}

std::vector<double> Diagnoser::instrumentPrediction(const Candidate& c, double b) const {
  std::vector<double> p(res_.baseline.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    p[i] = c.transform(res_.records[i].quantity, res_.baseline[i], b);
  return p;
}

double Diagnoser::sensitivity(const std::vector<double>& a, const std::vector<double>& b,
                              double scale) const {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    s = std::max(s, std::fabs(a[i] - b[i]) * scale / res_.set.sigma[i]);
  return s;
}

// How well `predicted` (with k fitted degrees of freedom) is consistent with the stated
// uncertainties: the p-value of chi2 over all records (n - k degrees of freedom) and of each
// quantity's chi2 on its own (n_q), the smallest of them times the number of tests (Bonferroni),
// at most 1. Per quantity, so that a few probe records that stay wrong are not hidden by
// hundreds of particle samples that fit.
double Diagnoser::adequacy(const std::vector<double>& predicted, int k) const {
  const auto& set = res_.set;
  const double n = static_cast<double>(set.size());
  double p = chiSquareSurvival(chiSquare(set, predicted), std::max(1.0, n - k));
  std::map<Quantity, std::pair<double, double>> perQuantity;  // chi2, n
  for (std::size_t i = 0; i < set.size(); ++i) {
    const double z = (predicted[i] - set.measured[i]) / set.sigma[i];
    auto& q = perQuantity[res_.records[i].quantity];
    q.first += z * z;
    q.second += 1;
  }
  if (perQuantity.size() > 1)
    for (const auto& [q, v] : perQuantity) p = std::min(p, chiSquareSurvival(v.first, v.second));
  const double tests = perQuantity.size() > 1 ? 1.0 + static_cast<double>(perQuantity.size()) : 1.0;
  return std::min(1.0, p * tests);
}

// One or two screening runs (none for an instrument, which is scored at once).
void Diagnoser::screen(CandidateResult& cr, std::vector<double>& xs,
                       std::vector<std::vector<double>>& ys) {
  const Candidate& c = cr.candidate;
  const auto& set = res_.set;
  if (c.kind == ExtensionKind::Instrument) {
    const auto& p = *c.parameter;
    cr.sensitivity =
        sensitivity(instrumentPrediction(c, p.upper), instrumentPrediction(c, p.lower), 1.0);
    cr.state = cr.sensitivity < kInsensitive ? "insensitive" : "evaluated";
    return;
  }
  if (!c.hasParameter()) {
    const Evaluation e = evaluate(c.apply(base_, 0.0), c.name);
    cr.runs = 1;
    if (!e.ok) {
      cr.state = "failed";
      cr.note = e.failure;
      return;
    }
    xs = {0.0};
    ys = {e.predicted};
    cr.sensitivity = sensitivity(e.predicted, res_.baseline, 1.0);
    cr.state = cr.sensitivity < kInsensitive ? "insensitive" : "evaluated";
    cr.predictedGain = res_.chi2Base - chiSquare(set, e.predicted);
    cr.evaluated = {{0.0, chiSquare(set, e.predicted)}};
    return;
  }
  const auto& p = *c.parameter;
  std::vector<double> at;
  if (p.neutral) {
    xs = {*p.neutral};
    ys = {res_.baseline};
    cr.evaluated.push_back({*p.neutral, res_.chi2Base});
    at = {p.start};
  } else {
    at = {p.start, std::min(p.upper, p.start + p.step)};
  }
  for (double v : at) {
    const Evaluation e = evaluate(c.apply(base_, v), c.name + " = " + exactText(v));
    ++cr.runs;
    if (!e.ok) {
      cr.state = "failed";
      cr.note = "screening run at " + exactText(v) + ": " + e.failure;
      return;
    }
    xs.push_back(v);
    ys.push_back(e.predicted);
    cr.evaluated.push_back({v, chiSquare(set, e.predicted)});
  }
  // The linear model through the two points, over the bounds.
  const std::size_t a = cr.evaluated[0].second <= cr.evaluated[1].second ? 0 : 1, b = 1 - a;
  const double dx = xs[b] - xs[a];
  double sjr = 0, sjj = 0;
  std::vector<double> jac(set.size());
  for (std::size_t i = 0; i < set.size(); ++i) {
    jac[i] = (ys[b][i] - ys[a][i]) / dx;
    const double w = 1 / (set.sigma[i] * set.sigma[i]);
    sjr += w * jac[i] * (set.measured[i] - ys[a][i]);
    sjj += w * jac[i] * jac[i];
  }
  double sens = 0;
  for (std::size_t i = 0; i < set.size(); ++i)
    sens = std::max(sens, std::fabs(jac[i]) * (p.upper - p.lower) / set.sigma[i]);
  cr.sensitivity = sens;
  if (sens < kInsensitive) {
    cr.state = "insensitive";
    return;
  }
  double delta = sjj > 0 ? sjr / sjj : 0;
  delta = std::clamp(delta, p.lower - xs[a], p.upper - xs[a]);
  const double linearGain = 2 * delta * sjr - delta * delta * sjj;
  const double predicted = std::min(cr.evaluated[a].second - linearGain, cr.evaluated[b].second);
  cr.predictedGain = res_.chi2Base - predicted;
  cr.state = "screened";
}

// The bounded 1-D search: runs where the surrogate of the runs so far puts the minimum, or a
// Gauss-Newton step beyond them when the minimum lies at the end of the runs.
void Diagnoser::fit(CandidateResult& cr, std::vector<double>& xs,
                    std::vector<std::vector<double>>& ys) {
  const auto& p = *cr.candidate.parameter;
  const auto& set = res_.set;
  const double range = p.upper - p.lower;
  for (int made = 0; made < o_.maxRunsPerFit && !stopped(); ++made) {
    const Surrogate s(xs, ys);
    const Predictor pred = [&s](double t) { return s(t); };
    const double lo = s.lowest(), hi = s.highest(), span = hi - lo;
    const ParameterFit f = fitParameter(set, pred, lo, hi);
    const double sig = curvatureSigma(set, pred, f.value, p.lower, p.upper);
    const double tol = std::max(1e-3 * range, std::isfinite(sig) ? 0.1 * sig : 0.0);
    double next = f.value;
    const bool atLow = f.value <= lo + 1e-9 * range && lo > p.lower + tol;
    const bool atHigh = f.value >= hi - 1e-9 * range && hi < p.upper - tol;
    if (atLow || atHigh) {
      const double edge = atLow ? lo : hi;
      const double h = 1e-3 * range;
      const auto y0 = s(edge), y1 = s(edge + (atLow ? -h : h));
      double sjr = 0, sjj = 0;
      for (std::size_t i = 0; i < set.size(); ++i) {
        const double j = (y1[i] - y0[i]) / (atLow ? -h : h), w = 1 / (set.sigma[i] * set.sigma[i]);
        sjr += w * j * (set.measured[i] - y0[i]);
        sjj += w * j * j;
      }
      double step = sjj > 0 ? sjr / sjj : 0;
      const double limit = std::max(4 * span, 0.05 * range);
      if (atLow)
        step = (step < 0) ? std::max(step, -limit) : -span / 2;
      else
        step = (step > 0) ? std::min(step, limit) : span / 2;
      next = std::clamp(edge + step, p.lower, p.upper);
    }
    double nearest = range;
    double nearestX = next;
    for (double x : xs)
      if (std::fabs(x - next) < nearest) {
        nearest = std::fabs(x - next);
        nearestX = x;
      }
    if (nearest < tol) {
      // Converged when the minimum is where a run already is and runs bracket it. A minimum at
      // the last run of the span is a guess of the surrogate from one side (between two runs it
      // is linear in each record): one run just beyond that edge decides it.
      const bool atEdge = (nearestX == lo && lo > p.lower + tol) || (nearestX == hi && hi < p.upper - tol);
      if (!atEdge) break;
      const double step = std::max(5 * tol, std::isfinite(sig) ? 3 * sig : 0.0);
      next = std::clamp(nearestX == lo ? lo - step : hi + step, p.lower, p.upper);
    }
    const Evaluation e =
        evaluate(cr.candidate.apply(base_, next), cr.candidate.name + " = " + exactText(next));
    ++cr.runs;
    if (!e.ok) {
      cr.note =
          "run at " + exactText(next) + " failed: " + e.failure + "; fitted within the runs before";
      break;
    }
    xs.push_back(next);
    ys.push_back(e.predicted);
    cr.evaluated.push_back({next, chiSquare(set, e.predicted)});
  }
  cr.state = "fitted";
}

void Diagnoser::score(CandidateResult& cr, const std::vector<double>& xs,
                      const std::vector<std::vector<double>>& ys) {
  const Candidate& c = cr.candidate;
  const auto& set = res_.set;
  const double n = static_cast<double>(set.size());
  const int k = c.degreesOfFreedom();
  CrossValidation cv;
  if (c.kind == ExtensionKind::Instrument) {
    const Predictor pred = [&](double b) { return instrumentPrediction(c, b); };
    const auto& p = *c.parameter;
    const ParameterFit f = fitParameter(set, pred, p.lower, p.upper);
    cr.value = f.value;
    cr.chi2 = f.chi2;
    cr.atBound = f.atBound;
    cr.sigma = curvatureSigma(set, pred, f.value, p.lower, p.upper);
    cr.predicted = pred(f.value);
    cv = crossValidate(set, pred, p.lower, p.upper);
  } else if (!c.hasParameter()) {
    cr.predicted = ys.front();
    cr.chi2 = chiSquare(set, cr.predicted);
    cv = crossValidateFixed(set, cr.predicted);
  } else {
    const Surrogate s(xs, ys);
    const Predictor pred = [&s](double t) { return s(t); };
    const ParameterFit f = fitParameter(set, pred, s.lowest(), s.highest());
    cr.value = f.value;
    cr.chi2 = f.chi2;
    const double tol = 1e-6 * (c.parameter->upper - c.parameter->lower);
    cr.atBound = f.value <= c.parameter->lower + tol || f.value >= c.parameter->upper - tol;
    cr.sigma = curvatureSigma(set, pred, f.value, c.parameter->lower, c.parameter->upper);
    cr.predicted = pred(f.value);
    cv = crossValidate(set, pred, s.lowest(), s.highest());
  }
  if (c.hasParameter() && n > k) cr.sigma *= std::max(1.0, std::sqrt(cr.chi2 / (n - k)));
  cr.heldOut = cv.heldOut;
  cr.heldOutChi2 = cv.heldOutChi2;
  cr.foldValues = cv.foldValues;
  cr.cvSpread = cv.spread;
  // The uncertainty is the larger of the two estimates: the curvature assumes a smooth response
  // and independent records, the spread of the fold fits does not.
  if (c.hasParameter()) cr.sigma = std::max(cr.sigma, cr.cvSpread);
  cr.deltaChi2 = res_.chi2Base - cr.chi2;
  cr.lrPValue = cr.deltaChi2 > 0 ? chiSquareSurvival(cr.deltaChi2, k) : 1.0;
  cr.aic = cr.chi2 + 2.0 * k;
  cr.bic = cr.chi2 + k * std::log(n);
  cr.fitPValue = adequacy(cr.predicted, k);
  cr.significant = cr.deltaChi2 >= threshold(k) && cr.heldOutChi2 < res_.chi2Base;
  cr.scored = true;
}

void Diagnoser::decide() {
  auto& cs = res_.candidates;
  auto order = [](const CandidateResult& r) {
    if (r.scored) return 0;
    if (r.state == "screened") return 1;
    if (r.state == "insensitive") return 2;
    if (r.state == "failed") return 3;
    if (r.state == "not applicable") return 4;
    return 5;
  };
  std::stable_sort(cs.begin(), cs.end(), [&](const CandidateResult& a, const CandidateResult& b) {
    if (order(a) != order(b)) return order(a) < order(b);
    if (a.scored) return a.heldOutChi2 < b.heldOutChi2;
    if (a.state == "screened") return a.predictedGain > b.predictedGain;
    return false;
  });
  std::vector<int> sig;
  for (std::size_t i = 0; i < cs.size(); ++i)
    if (cs[i].scored && cs[i].significant) sig.push_back(static_cast<int>(i));
  const double a = o_.alpha;
  std::ostringstream v;
  v.precision(4);
  res_.chosen = -1;
  if (sig.empty()) {
    if (res_.pBase >= a) {
      res_.status = "no significant deficiency";
      v << "No significant deficiency: the baseline's chi2 = " << res_.chi2Base
        << " for n = " << res_.set.size()
        << " records is consistent with the stated uncertainties, overall and per quantity (p = "
        << res_.pBase << " >= alpha = " << a
        << "), and no candidate improves it by more than the threshold (" << res_.threshold1
        << " for one degree of freedom, Bonferroni over " << res_.tested << " candidates).";
    } else {
      res_.status = "unexplained residual";
      v << "Unexplained residual: the baseline's chi2 = " << res_.chi2Base
        << " for n = " << res_.set.size()
        << " records is not consistent with the stated uncertainties, overall or for a quantity (p "
           "= "
        << res_.pBase << "), and no candidate of the catalogue explains it significantly.";
    }
  } else {
    const CandidateResult& best = cs[static_cast<std::size_t>(sig.front())];
    if (best.fitPValue < a) {
      res_.status = "unexplained residual";
      v << "Unexplained residual: the best candidate, " << best.candidate.name
        << ", lowers chi2 from " << res_.chi2Base << " to " << best.chi2 << " (held out "
        << best.heldOutChi2
        << "), but what remains is still not consistent with the stated uncertainties, overall or "
           "for a quantity (p = "
        << best.fitPValue << " < " << a
        << "): something outside the catalogue, or several causes at once.";
    } else {
      res_.chosen = sig.front();
      // Every other significant and adequate candidate must be separated from the best: by
      // Vuong's test on the held-out residuals at alpha, and by at least `ambiguity` in held-out
      // chi2.
      const double zCrit = normalQuantile(1 - a);
      for (std::size_t k = 1; k < sig.size(); ++k) {
        const CandidateResult& other = cs[static_cast<std::size_t>(sig[k])];
        if (other.fitPValue < a) continue;
        const double vs = vuongStatistic(res_.set, best.heldOut, other.heldOut);
        if (vs < zCrit || other.heldOutChi2 - best.heldOutChi2 < o_.ambiguity) {
          res_.tied.push_back(sig[k]);
          res_.vuong.push_back(vs);
        }
      }
      const bool tie = !res_.tied.empty();
      res_.status = tie ? "ambiguous" : "cause";
      v << (tie ? "Ambiguous: " : "Cause: ") << best.candidate.name << " (" << best.candidate.cause
        << ")";
      if (best.candidate.hasParameter())
        v << " = " << best.value << " +- " << best.sigma
          << unitSuffix(best.candidate.parameter->unit);
      v << ": held-out chi2 " << res_.chi2Base << " -> " << best.heldOutChi2 << " (in-sample "
        << best.chi2 << ", n = " << res_.set.size() << ", p = " << best.fitPValue << ")";
      if (tie) {
        v << "; but";
        for (std::size_t k = 0; k < res_.tied.size(); ++k) {
          const CandidateResult& other = cs[static_cast<std::size_t>(res_.tied[k])];
          v << (k ? ";" : "") << " " << other.candidate.name;
          if (other.candidate.hasParameter())
            v << " = " << other.value << unitSuffix(other.candidate.parameter->unit);
          v << " (held-out chi2 " << other.heldOutChi2 << ", Vuong " << res_.vuong[k] << ")";
        }
        v << " explain" << (res_.tied.size() == 1 ? "s" : "")
          << " the data about as well (Vuong statistic below " << zCrit
          << " or held-out chi2 within " << o_.ambiguity << "): the data cannot tell them apart.";
      } else {
        v << ".";
      }
    }
  }
  res_.verdict = v.str();
}

void Diagnoser::extend() {
  if (res_.chosen < 0) return;
  const CandidateResult& cr = res_.candidates[static_cast<std::size_t>(res_.chosen)];
  const Candidate& c = cr.candidate;
  res_.extendedConfig = (fs::path(o_.outDir) / "extended.yaml").string();
  std::ostringstream head;
  head << "# armorflow diagnose: " << o_.configPath << " extended by " << c.name << " ("
       << c.summary << ")\n";
  if (c.hasParameter())
    head << "# " << c.parameter->key << " = " << exactText(cr.value) << " +- " << fmt(cr.sigma)
         << " " << c.parameter->unit << " (fitted to " << o_.measuredPath << ", case "
         << o_.caseName << ")\n";
  config::Document doc = base_;
  if (c.kind == ExtensionKind::Instrument) {
    head << "# a non-physical cause: the model is unchanged; read the measured probe means as "
         << (c.name == "instrument_gain" ? "(1 + b) x true" : "true + b") << " (report.md)\n";
  } else {
    doc = c.apply(base_, cr.value);
  }
  {
    std::ofstream out(res_.extendedConfig);
    out << head.str() << doc.dump();
    if (!out) throw ioError("cannot write " + res_.extendedConfig);
  }
  if (c.kind == ExtensionKind::Instrument) {
    res_.extended = cr.predicted;
    res_.extendedOk = true;
    res_.extendedRunDir = "";
  } else {
    res_.extendedRunDir = (fs::path(o_.outDir) / "extended").string();
    std::error_code ec;
    fs::remove_all(res_.extendedRunDir, ec);
    say("rerun of the extended config into " + res_.extendedRunDir);
    const ModelRun r = runner_.run(doc, res_.extendedRunDir);
    if (r.exitCode != 0) {
      res_.extendedFailure = "run failed (exit " + std::to_string(r.exitCode) + "): " + r.message;
    } else {
      try {
        std::lock_guard<std::mutex> l(g_hdf5);
        const MeasuredData sim = extractSimulated(r.dir, eo_);
        const Comparison cmp = compare(used_, sim, co_);
        res_.extended.assign(res_.records.size(), std::nan(""));
        std::size_t matched = 0;
        for (const auto& x : cmp.residuals) {
          if (!wanted(x)) continue;
          const auto it = index_.find(x.record);
          if (it == index_.end()) continue;
          res_.extended[it->second] = x.simulated;
          ++matched;
        }
        res_.extendedOk = matched == res_.records.size();
        if (!res_.extendedOk) res_.extendedFailure = "records without a counterpart in the rerun";
      } catch (const Error& e) {
        res_.extendedFailure = e.what();
      }
    }
  }
  res_.heldOutMetrics = metricsFor(res_, cr.heldOut);
  if (res_.extendedOk) {
    res_.extendedMetrics = metricsFor(res_, res_.extended);
    res_.extendedPattern = residualPattern(res_, res_.extended);
  }
}

DiagnosisResult Diagnoser::run() {
  const auto t0 = std::chrono::steady_clock::now();
  res_.caseName = o_.caseName;
  res_.fit = o_.fit;
  {
    const YAML::Node origin = base_.at("grid.origin");
    res_.zBed = origin && origin.IsSequence() && origin.size() == 3 ? origin[2].as<double>() : 0.0;
  }
  say("baseline run of " + o_.configPath);
  const Evaluation baseRun = evaluate(base_, "baseline");
  if (!baseRun.ok)
    throw Error(ExitCode::ChildFailed,
                "diagnose: the baseline run failed, nothing to diagnose: " + baseRun.failure);
  if (res_.records.empty())
    throw configError(o_.measuredPath +
                      ": no records of the quantities to fit with an uncertainty in case '" +
                      o_.caseName + "'");
  defineRecords(baseRun);
  res_.chi2Base = chiSquare(res_.set, res_.baseline);
  res_.pBase = adequacy(res_.baseline, 0);
  res_.baseMetrics = metricsFor(res_, res_.baseline);
  res_.basePattern = residualPattern(res_, res_.baseline);
  {
    std::ostringstream l;
    l << "baseline: chi2 " << fmt(res_.chi2Base) << " for n = " << res_.set.size()
      << " records (p = " << fmt(res_.pBase, 3) << "), " << res_.set.folds
      << " cross-validation folds";
    say(l.str());
    if (res_.skippedSamples > 0)
      say("warning: " + std::to_string(res_.skippedSamples) +
          " measured particle sample(s) lie outside the baseline run's time span and are not "
          "compared");
  }

  // Candidates: the catalogue for this config, filtered.
  std::set<RecordKind> kinds;
  for (const auto& r : res_.records) kinds.insert(kindOf(r.quantity));
  auto listed = [](const std::vector<std::string>& list, const Candidate& c) {
    return std::find(list.begin(), list.end(), c.name) != list.end() ||
           std::find(list.begin(), list.end(), c.family) != list.end();
  };
  for (auto& c : candidatesFor(base_)) {
    CandidateResult cr;
    cr.candidate = std::move(c);
    const Candidate& cc = cr.candidate;
    if ((!o_.only.empty() && !listed(o_.only, cc)) || listed(o_.exclude, cc)) {
      cr.state = "excluded";
      cr.note = "not asked for (--candidates / --exclude)";
    } else if (!cc.notApplicable.empty()) {
      cr.state = "not applicable";
      cr.note = cc.notApplicable;
    } else if (std::none_of(kinds.begin(), kinds.end(),
                            [&](RecordKind k) { return cc.affectsKind(k); })) {
      cr.state = "not applicable";
      cr.note = "acts on records the data do not hold";
    } else {
      cr.state = "pending";
    }
    res_.candidates.push_back(std::move(cr));
  }
  std::vector<std::size_t> active;
  for (std::size_t i = 0; i < res_.candidates.size(); ++i)
    if (res_.candidates[i].state == "pending") active.push_back(i);
  res_.tested = static_cast<int>(active.size());
  res_.threshold1 = threshold(1);
  std::vector<std::vector<double>> xs(res_.candidates.size());
  std::vector<std::vector<std::vector<double>>> ys(res_.candidates.size());

  say("screening " + std::to_string(active.size()) + " candidates");
  parallel(active.size(), [&](std::size_t k) {
    const std::size_t i = active[k];
    screen(res_.candidates[i], xs[i], ys[i]);
  });
  // The most promising parameter candidates are fitted.
  std::vector<std::size_t> toFit;
  for (std::size_t i : active) {
    auto& cr = res_.candidates[i];
    if (cr.state != "screened") continue;
    const double need = o_.screenFraction * threshold(cr.candidate.degreesOfFreedom());
    if (cr.predictedGain >= need) {
      toFit.push_back(i);
    } else {
      cr.note =
          "predicted gain " + fmt(cr.predictedGain, 3) + " below the fit threshold " + fmt(need, 3);
    }
  }
  std::stable_sort(toFit.begin(), toFit.end(), [&](std::size_t a, std::size_t b) {
    return res_.candidates[a].predictedGain > res_.candidates[b].predictedGain;
  });
  if (static_cast<int>(toFit.size()) > o_.maxFits) {
    for (std::size_t k = static_cast<std::size_t>(o_.maxFits); k < toFit.size(); ++k)
      res_.candidates[toFit[k]].note =
          "not among the " + std::to_string(o_.maxFits) + " most promising (--max-fits)";
    toFit.resize(static_cast<std::size_t>(o_.maxFits));
  }
  if (!toFit.empty()) say("fitting " + std::to_string(toFit.size()) + " candidates");
  parallel(toFit.size(), [&](std::size_t k) {
    const std::size_t i = toFit[k];
    fit(res_.candidates[i], xs[i], ys[i]);
  });
  for (std::size_t i : active) {
    auto& cr = res_.candidates[i];
    if (cr.state == "evaluated" || cr.state == "fitted") score(cr, xs[i], ys[i]);
  }
  res_.interrupted = stopped();
  decide();
  say(res_.verdict);
  if (!res_.interrupted) extend();
  res_.runsMade = cache_.runsMade();
  res_.runsReused = cache_.runsReused();
  res_.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return std::move(res_);
}

}  // namespace

std::vector<Quantity> defaultDiagnosisQuantities(const MeasuredData& d) {
  std::vector<Quantity> q;
  const bool speed = std::any_of(d.probes.begin(), d.probes.end(),
                                 [](const auto& p) { return p.meanSpeed.has_value(); });
  const bool comps = std::any_of(d.probes.begin(), d.probes.end(),
                                 [](const auto& p) { return p.meanVelocity.has_value(); });
  if (speed)
    q.push_back(Quantity::MeanSpeed);
  else if (comps)
    q.push_back(Quantity::MeanVelocity);
  if (!d.counts.empty()) q.push_back(Quantity::DisplacedCount);
  if (!d.heightDifferences.empty() &&
      std::all_of(d.heightDifferences.begin(), d.heightDifferences.end(),
                  [](const auto& g) { return g.uncertainty.has_value(); }))
    q.push_back(Quantity::HeightDifference);
  if (!d.particles.empty() &&
      std::all_of(d.particles.begin(), d.particles.end(),
                  [](const auto& s) { return s.positionUncertainty.has_value(); }))
    q.push_back(Quantity::ParticlePosition);
  const bool anyVelocity = std::any_of(d.particles.begin(), d.particles.end(),
                                       [](const auto& s) { return !s.velocity.empty(); });
  if (anyVelocity && std::all_of(d.particles.begin(), d.particles.end(), [](const auto& s) {
        return s.velocity.empty() || s.velocityUncertainty.has_value();
      }))
    q.push_back(Quantity::ParticleVelocity);
  return q;
}

void prepareDiagnosis(const config::Document& base, const MeasuredData& measured,
                      DiagnosisOptions& o) {
  if (!(o.alpha > 0 && o.alpha < 1))
    throw Error(ExitCode::Usage, "diagnose: --alpha must be in (0, 1)");
  if (!(o.ambiguity >= 0)) throw Error(ExitCode::Usage, "diagnose: --ambiguity must be >= 0");
  if (o.folds < 2) throw Error(ExitCode::Usage, "diagnose: --folds must be at least 2");
  if (o.timeBlocks < 1) throw Error(ExitCode::Usage, "diagnose: --time-blocks must be at least 1");
  if (o.maxFits < 0 || o.maxRunsPerFit < 0)
    throw Error(ExitCode::Usage, "diagnose: --max-fits and --max-runs-per-fit must be >= 0");
  if (o.jobs < 1) throw Error(ExitCode::Usage, "diagnose: --jobs must be at least 1");
  if (o.outDir.empty()) throw Error(ExitCode::Usage, "diagnose: --out DIR is required");
  const auto all = candidatesFor(base);
  for (const auto* list : {&o.only, &o.exclude})
    for (const auto& name : *list) {
      const bool known = findCandidate(all, name) ||
                         std::any_of(extensionRegistry().begin(), extensionRegistry().end(),
                                     [&](const ExtensionFamily& f) { return f.name == name; });
      if (!known)
        throw Error(ExitCode::Usage, "diagnose: unknown candidate '" + name + "' for " +
                                         base.file() + " (candidates: " + candidateNames(all) +
                                         ")");
    }
  if (o.fit.empty()) {
    // The case is needed for the defaults; checkMeasuredForModel chooses it the same way.
    std::string c = o.caseName;
    const auto cases = measured.cases();
    if (c.empty() && cases.size() == 1) c = cases.front();
    if (!c.empty()) o.fit = defaultDiagnosisQuantities(measured.only(c));
  }
  checkMeasuredForModel(base, measured, o.measuredPath, o.caseName, o.fit);
}

DiagnosisResult diagnose(const config::Document& base, const MeasuredData& measured,
                         const DiagnosisOptions& o, ModelRunner& runner, std::ostream* log,
                         const std::atomic<bool>* stop) {
  Diagnoser d(base, measured, o, runner, log, stop);
  return d.run();
}

}  // namespace armorflow::analysis
