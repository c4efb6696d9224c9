#include "armorflow/analysis/DiagnosisFit.hpp"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/tools/minima.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

namespace armorflow::analysis {

double chiSquare(const RecordSet& r, const std::vector<double>& p, int skip, int only) {
  assert(p.size() == r.size());
  double s = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (skip >= 0 && r.fold[i] == skip) continue;
    if (only >= 0 && r.fold[i] != only) continue;
    const double z = (p[i] - r.measured[i]) / r.sigma[i];
    s += z * z;
  }
  return s;
}

Surrogate::Surrogate(std::vector<double> x, std::vector<std::vector<double>> y) {
  assert(x.size() == y.size() && !x.empty());
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  for (std::size_t k : order) {
    x_.push_back(x[k]);
    y_.push_back(std::move(y[k]));
  }
  const std::size_t n = x_.size(), m = y_.front().size();
  d_.assign(n, std::vector<double>(m, 0.0));
  if (n < 2) return;
  // Fritsch–Carlson slopes: harmonic mean of the neighbouring secants where they agree in
  // sign, zero where they do not; one-sided three-point ends, limited to keep monotonicity.
  std::vector<double> h(n - 1);
  for (std::size_t j = 0; j + 1 < n; ++j) h[j] = x_[j + 1] - x_[j];
  for (std::size_t i = 0; i < m; ++i) {
    std::vector<double> del(n - 1);
    for (std::size_t j = 0; j + 1 < n; ++j) del[j] = (y_[j + 1][i] - y_[j][i]) / h[j];
    if (n == 2) {
      d_[0][i] = d_[1][i] = del[0];
      continue;
    }
    for (std::size_t j = 1; j + 1 < n; ++j) {
      if (del[j - 1] * del[j] <= 0) {
        d_[j][i] = 0;
      } else {
        const double w1 = 2 * h[j] + h[j - 1], w2 = h[j] + 2 * h[j - 1];
        d_[j][i] = (w1 + w2) / (w1 / del[j - 1] + w2 / del[j]);
      }
    }
    auto end = [](double h0, double h1, double d0, double d1) {
      double d = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
      if (d * d0 <= 0)
        d = 0;
      else if (d0 * d1 <= 0 && std::fabs(d) > std::fabs(3 * d0))
        d = 3 * d0;
      return d;
    };
    d_[0][i] = end(h[0], h[1], del[0], del[1]);
    d_[n - 1][i] = end(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
  }
}

std::vector<double> Surrogate::operator()(double t) const {
  const std::size_t n = x_.size(), m = y_.front().size();
  if (n == 1) return y_.front();
  std::vector<double> out(m);
  if (t <= x_.front() || t >= x_.back()) {
    const std::size_t j = t <= x_.front() ? 0 : n - 1;
    for (std::size_t i = 0; i < m; ++i) out[i] = y_[j][i] + d_[j][i] * (t - x_[j]);
    return out;
  }
  const std::size_t j =
      static_cast<std::size_t>(std::upper_bound(x_.begin(), x_.end(), t) - x_.begin()) - 1;
  const double h = x_[j + 1] - x_[j], s = (t - x_[j]) / h;
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
  for (std::size_t i = 0; i < m; ++i)
    out[i] = h00 * y_[j][i] + h10 * h * d_[j][i] + h01 * y_[j + 1][i] + h11 * h * d_[j + 1][i];
  return out;
}

ParameterFit fitParameter(const RecordSet& r, const Predictor& p, double lo, double hi, int skip) {
  assert(lo <= hi);
  auto f = [&](double t) { return chiSquare(r, p(t), skip); };
  ParameterFit best;
  if (!(hi > lo)) {
    best.value = lo;
    best.chi2 = f(lo);
    best.atBound = true;
    return best;
  }
  constexpr int kScan = 64;
  std::vector<double> fs(kScan + 1);
  std::size_t k = 0;
  for (int j = 0; j <= kScan; ++j) {
    fs[static_cast<std::size_t>(j)] = f(lo + (hi - lo) * j / kScan);
    if (fs[static_cast<std::size_t>(j)] < fs[k]) k = static_cast<std::size_t>(j);
  }
  const double a = lo + (hi - lo) * static_cast<double>(k == 0 ? 0 : k - 1) / kScan;
  const double b =
      lo + (hi - lo) * static_cast<double>(std::min<std::size_t>(k + 1, kScan)) / kScan;
  std::uintmax_t iterations = 200;
  const auto m = boost::math::tools::brent_find_minima(f, a, b, 40, iterations);
  best.value = m.first;
  best.chi2 = m.second;
  if (fs[k] < best.chi2) {  // Brent cannot be worse than the scan; keep the better
    best.value = lo + (hi - lo) * static_cast<double>(k) / kScan;
    best.chi2 = fs[k];
  }
  const double tol = 1e-6 * (hi - lo);
  best.atBound = best.value <= lo + tol || best.value >= hi - tol;
  return best;
}

double curvatureSigma(const RecordSet& r, const Predictor& p, double value, double lo, double hi) {
  // The derivative is taken over +-h with h the uncertainty itself (a fixed point, from 1e-3 of
  // the range): a response that is rough on scales below its uncertainty (stick-slip of
  // contacts, a stone that moves or not) does not make the fit look sharper than it is.
  auto at = [&](double h) {
    const double a = std::max(lo, value - h), b = std::min(hi, value + h);
    if (!(b > a)) return std::numeric_limits<double>::infinity();
    const auto pa = p(a), pb = p(b);
    double info = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double j = (pb[i] - pa[i]) / (b - a) / r.sigma[i];
      info += j * j;
    }
    return info > 0 ? 1 / std::sqrt(info) : std::numeric_limits<double>::infinity();
  };
  const double range = std::max(hi - lo, 1e-12);
  double h = 1e-3 * range, sigma = at(h);
  for (int k = 0; k < 4 && std::isfinite(sigma) && sigma > h; ++k) {
    h = std::min(sigma, range / 2);
    sigma = at(h);
  }
  return sigma;
}

CrossValidation crossValidate(const RecordSet& r, const Predictor& p, double lo, double hi) {
  CrossValidation cv;
  cv.heldOut.assign(r.size(), 0.0);
  for (int k = 0; k < r.folds; ++k) {
    const ParameterFit fit = fitParameter(r, p, lo, hi, k);
    cv.foldValues.push_back(fit.value);
    const auto pred = p(fit.value);
    for (std::size_t i = 0; i < r.size(); ++i)
      if (r.fold[i] == k) cv.heldOut[i] = pred[i];
  }
  cv.heldOutChi2 = chiSquare(r, cv.heldOut);
  const double n = static_cast<double>(cv.foldValues.size());
  if (n > 1) {
    const double mean = std::accumulate(cv.foldValues.begin(), cv.foldValues.end(), 0.0) / n;
    double ss = 0;
    for (double v : cv.foldValues) ss += (v - mean) * (v - mean);
    cv.spread = std::sqrt((n - 1) / n * ss);
  }
  return cv;
}

CrossValidation crossValidateFixed(const RecordSet& r, const std::vector<double>& predicted) {
  CrossValidation cv;
  cv.heldOut = predicted;
  cv.heldOutChi2 = chiSquare(r, predicted);
  return cv;
}

double vuongStatistic(const RecordSet& r, const std::vector<double>& a,
                      const std::vector<double>& b) {
  const std::size_t n = r.size();
  if (n < 2) return 0.0;
  std::vector<double> d(n);
  double mean = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double za = (a[i] - r.measured[i]) / r.sigma[i], zb = (b[i] - r.measured[i]) / r.sigma[i];
    d[i] = 0.5 * (zb * zb - za * za);
    mean += d[i];
  }
  mean /= static_cast<double>(n);
  double ss = 0;
  for (double v : d) ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / static_cast<double>(n));
  return sd > 0 ? std::sqrt(static_cast<double>(n)) * mean / sd : 0.0;
}

double normalQuantile(double p) {
  return boost::math::quantile(boost::math::normal_distribution<double>(), p);
}

double chiSquareSurvival(double x, double dof) {
  if (!(dof > 0)) return x > 0 ? 0.0 : 1.0;
  if (!(x > 0)) return 1.0;
  if (!std::isfinite(x)) return 0.0;
  return boost::math::cdf(
      boost::math::complement(boost::math::chi_squared_distribution<double>(dof), x));
}

double chiSquareQuantile(double p, double dof) {
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

}  // namespace armorflow::analysis
