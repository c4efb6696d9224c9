#pragma once
// Metrics and residual patterns of a set of predictions of the diagnosis records (internal to
// Diagnosis.cpp and DiagnosisReport.cpp).
#include <vector>

#include "armorflow/analysis/Diagnosis.hpp"

namespace armorflow::analysis {

// Per fitted quantity: bias, RMSE, in units of sigma, chi2 of `predicted` against the records.
std::vector<Metrics> metricsFor(const DiagnosisResult& r, const std::vector<double>& predicted);

// For people: per quantity the bias and RMSE (also in sigma), the bias per flow step, trends of
// residual/sigma with position along the flow, height above the bed, speed and time (Pearson
// r, shown when |r| >= 0.5 over at least 4 records), and the largest residuals.
ResidualPattern residualPattern(const DiagnosisResult& r, const std::vector<double>& predicted);

}  // namespace armorflow::analysis
