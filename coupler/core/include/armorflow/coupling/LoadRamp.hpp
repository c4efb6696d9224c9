#pragma once
// The load ramp at the start of a flow step (docs/coupler.md, "One-way"): the fluid loads on the
// DEM rise from 0 to their full value instead of arriving at once, as the flume's pumps raise the
// flow over minutes. A sudden start is one of the seed paper's reported instabilities; in the flume
// campaigns the step in load moved most of the stones that moved at all (docs/flume.md).

namespace armorflow::coupling {

// Half-cosine ramp lambda(t) = (1 - cos(pi t / T)) / 2 for 0 <= t <= T, 0 before, 1 after; with
// zero slope at both ends (OpenFOAM's Function1 "halfCosineRamp"). T <= 0: a step (1 for t >= 0).
// t in s since the ramp started, T in s.
double halfCosineRamp(double t, double duration);

}  // namespace armorflow::coupling
