// Reads MLCM training groups (tandem::fit::MlcmGroup) from a long-format table: one row per sample,
// one column naming the group (numeric: a group id, or the speed itself), the speed (or a Froude
// number), optionally the period, the cycle phase in percent and the hip and knee angles in degrees.
// Every column is named explicitly; nothing is guessed. Rows of a group are ordered by the phase
// column; a 100 % row that repeats the 0 % row of a one-cycle group is dropped (the cycle is
// periodic). Problems are DataError naming the file, the group and the column.
#pragma once

#include <string>
#include <vector>

#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/io/errors.hpp"

namespace tandem::io {

struct MlcmGroupColumns {
  std::string group;          ///< column whose value identifies a group (e.g. "froude_speed")
  std::string speed;          ///< speed column, in speed_factor units (empty if froude is used)
  double speed_factor = 1;    ///< value x factor = m/s (1 for m/s, 1/3.6 for km/h)
  std::string froude;         ///< Froude-number column: v = Fr sqrt(g leg_length) (empty if speed is used)
  double leg_length = 0;      ///< m, for the Froude conversion
  std::string period;         ///< period column, s (empty: use period_table or period_fixed)
  std::vector<double> period_table;  ///< s, one per group in ascending order of the group value
  double period_fixed = 0;    ///< s, the same period for every group
  std::string phase;          ///< cycle phase column, percent of the gait cycle 0..100
  std::string hip_deg, knee_deg;  ///< angle columns, degrees
  double hip_sign = 1, knee_sign = 1;  ///< multiply to make flexion positive
};

/// Groups in ascending order of the group value; labels are the group column's values.
std::vector<fit::MlcmGroup> read_mlcm_groups(const std::string& path, const MlcmGroupColumns& c);

}  // namespace tandem::io
