#pragma once
// The numerics of the diagnosis (docs/diagnosis.md), free of runs and files so that they can be
// tested on analytic models: the weighted misfit of a set of records, a smooth surrogate of a
// candidate's predictions between the parameter values that were run, the bounded 1-D fit with
// its uncertainty, cross-validation over folds of records, and the chi-square distribution.
//
//   chi2(theta) = sum_i ((p_i(theta) - m_i) / sigma_i)^2
//
// p_i(theta) are the predictions of record i (the simulated value, or what the instrument would
// read), m_i the measured value, sigma_i its stated uncertainty.
#include <functional>
#include <vector>

namespace armorflow::analysis {

struct RecordSet {
  std::vector<double> measured;  // m_i
  std::vector<double> sigma;     // sigma_i > 0
  std::vector<int> fold;         // cross-validation fold of each record, 0 .. folds - 1
  int folds = 0;
  std::size_t size() const { return measured.size(); }
};

// chi2 of `predicted` over all records, or only those of fold `only` (>= 0), or all but those
// of fold `skip` (>= 0).
double chiSquare(const RecordSet& r, const std::vector<double>& predicted, int skip = -1,
                 int only = -1);

// The predictions of every record at a parameter value.
using Predictor = std::function<std::vector<double>(double)>;

// Monotone piecewise-cubic Hermite interpolation (Fritsch & Carlson 1980, SIAM J. Numer. Anal.
// 17:238) of each record over the parameter values that were run: exact at those values, no
// overshoot between them, linear for two values. Evaluated outside the run values it is
// continued linearly with the end slopes.
class Surrogate {
 public:
  // x: parameter values (any order, distinct), y[j]: the predictions of every record at x[j].
  Surrogate(std::vector<double> x, std::vector<std::vector<double>> y);
  std::vector<double> operator()(double theta) const;
  double lowest() const { return x_.front(); }
  double highest() const { return x_.back(); }
  std::size_t points() const { return x_.size(); }

 private:
  std::vector<double> x_;
  std::vector<std::vector<double>> y_, d_;  // [point][record]: values, slopes
};

struct ParameterFit {
  double value = 0;  // the minimiser
  double chi2 = 0;   // chi2 at it (over the records used)
  bool atBound = false;
};

// Minimises chi2 over [lo, hi] (records of fold `skip` left out if skip >= 0): a scan of 65
// points, then Brent's method (Boost.Math brent_find_minima) between the neighbours of the best.
ParameterFit fitParameter(const RecordSet& r, const Predictor& p, double lo, double hi,
                          int skip = -1);

// Standard uncertainty of the fitted value from the curvature of chi2 in the Gauss-Newton
// approximation: 1 / sqrt(sum_i (dp_i/dtheta / sigma_i)^2) (so that chi2 rises by 1 at one
// sigma); the derivative by central differences over +-h within [lo, hi], h the result itself
// (iterated from 1e-3 of the range), so that roughness below that scale does not count.
// Infinity if insensitive.
double curvatureSigma(const RecordSet& r, const Predictor& p, double value, double lo, double hi);

struct CrossValidation {
  double heldOutChi2 = 0;          // sum over folds of chi2 of the held-out records
  std::vector<double> heldOut;     // the held-out prediction of each record
  std::vector<double> foldValues;  // the parameter fitted without each fold (empty: no parameter)
  double spread = 0;               // jackknife standard error of the fitted value from foldValues
};

// Each fold is predicted with the parameter fitted on the other folds.
CrossValidation crossValidate(const RecordSet& r, const Predictor& p, double lo, double hi);
// A model without parameters: its held-out predictions are its predictions.
CrossValidation crossValidateFixed(const RecordSet& r, const std::vector<double>& predicted);

// Vuong's (1989, Econometrica 57:307) closeness test of two non-nested models from their
// held-out predictions: d_i = (z_B,i^2 - z_A,i^2) / 2, z = (prediction - measured) / sigma,
// V = sqrt(n) mean(d) / sd(d); asymptotically N(0, 1) when both are equally close to the truth,
// large and positive when A is closer. 0 when the two predict the same.
double vuongStatistic(const RecordSet& r, const std::vector<double>& a,
                      const std::vector<double>& b);

// The standard normal quantile (Boost.Math).
double normalQuantile(double p);

// The chi-square distribution with `dof` degrees of freedom (Boost.Math).
double chiSquareSurvival(double x, double dof);  // P(X > x)
double chiSquareQuantile(double p, double dof);  // x with P(X <= x) = p

}  // namespace armorflow::analysis
