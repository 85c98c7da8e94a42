// The ranges of the solver's input: every magnitude a problem or its options
// may hold, and why. Inside them the solver's arithmetic cannot overflow or
// underflow into a NaN (a squared tip miss stays below ~1e11 mm^2, a loss
// scale squared above 1e-12 mm^2), which is what keeps Ceres' CHECKs on the
// loss (corrector.cc: rho'(s) > 0, |r|^2 >= 0) out of reach; outside them a
// number is a unit mistake or garbage, never a measurement.
//
// Checked twice: by the engine edge (engine/convert.cc), whose refusals name
// the field ("poses[3].position.x: 1e+20 mm is beyond ..."), and by the
// solver itself (Solve() refuses what the edge would have), so that no
// caller of the solver, through the edge or not, can take the process down.
// The edge's messages carry a pose's source, so that a log's row is named
// by its file and line ("... (log.csv:5)").
#ifndef TCPCAL_SOLVER_LIMITS_H_
#define TCPCAL_SOLVER_LIMITS_H_

#include <cmath>

namespace tcpcal {

// Flange positions, pins and a robot model's link offsets, per coordinate,
// mm: 100 m. The largest industrial arms reach under 5 m and robots on
// tracks or gantries a few tens of metres; a coordinate beyond 100 m from
// the base is a unit mistake (m taken for um) or garbage.
inline constexpr double kMaxWorldCoordinateMm = 1e5;

// A TCP in the flange frame (a CAD TCP, a reference tool's TCP), per
// coordinate, mm: 10 m. Tools on a robot flange are at most a few metres
// long.
inline constexpr double kMaxTcpCoordinateMm = 1e4;

// A touch noise sigma given (sigma_mm, a CAD TCP's sigma), mm: from 1 nm
// (below the resolution of any robot or measuring arm) to 1 m (no longer a
// touch of a pin).
inline constexpr double kMinSigmaMm = 1e-6;
inline constexpr double kMaxSigmaMm = 1e3;

// A robust loss scale given (loss_scale_mm), mm: from 1 nm to the size of
// the world range (beyond it every pose is an inlier anyway).
inline constexpr double kMinLossScaleMm = 1e-6;
inline constexpr double kMaxLossScaleMm = kMaxWorldCoordinateMm;

// The outlier threshold given, in sigmas: below 1 sigma most clean touches
// (80%) would be outliers; above 1000 none ever is.
inline constexpr double kMinOutlierThresholdSigma = 1.0;
inline constexpr double kMaxOutlierThresholdSigma = 1e3;

// Angles (Euler angles in degrees, a rotation vector's angle, joint values
// and offsets in radians): 1000 turns. Controllers log within a turn or two
// (endless wrist axes a few hundred turns); beyond 1000 turns a double keeps
// too few digits of the fraction of a turn to say which rotation is meant
// (at 1e241 rad it keeps none: sin and cos of it are noise).
inline constexpr double kMaxAngleTurns = 1000.0;
inline constexpr double kMaxAngleDeg = 360.0 * kMaxAngleTurns;
inline constexpr double kMaxAngleRad = 2.0 * M_PI * kMaxAngleTurns;

// A covariance given (a reference TCP's), per entry, mm^2: a standard
// deviation of kMaxTcpCoordinateMm.
inline constexpr double kMaxCovarianceMm2 =
    kMaxTcpCoordinateMm * kMaxTcpCoordinateMm;

// |v| <= limit, false for NaN.
inline bool WithinLimit(double v, double limit) { return std::abs(v) <= limit; }

}  // namespace tcpcal

#endif  // TCPCAL_SOLVER_LIMITS_H_
