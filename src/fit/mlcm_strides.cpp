#include "tandem/fit/mlcm_strides.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

namespace tandem::fit {

std::vector<MlcmGroup> mlcm_groups_from_strides(const SagittalKinematics& k, const MlcmStrideOptions& o,
                                                std::vector<std::string>* rejected) {
  const io::Trial& t = k.trial;
  if (o.hip != io::Joint::kThigh && o.hip != io::Joint::kHip)
    throw io::DataError(t.source + ": the MLCM hip input is the thigh inclination or the hip joint angle");
  if (o.samples_per_cycle < 10) throw io::DataError(t.source + ": at least 10 samples per stride are needed");
  std::string stem = std::filesystem::path(t.source).stem().string();
  std::vector<MlcmGroup> out;
  const double t_first = t.time(0), t_last = t.time(t.time.size() - 1);
  for (io::Side side : {io::Side::kLeft, io::Side::kRight}) {
    const io::Channel& hip = t.get(o.hip, side);
    const io::Channel& knee = t.get(io::Joint::kKnee, side);
    int n_side = 0;
    for (const GaitCycle& c : gait_cycles(t.events, side, o.limits, rejected)) {
      const std::string label = stem + ":" + (side == io::Side::kLeft ? "L" : "R") + std::to_string(++n_side);
      if (c.start < t_first || c.end > t_last) {
        if (rejected) {
          std::ostringstream m;
          m << label << ": stride " << c.start << "-" << c.end << " s is not inside the marker record " << t_first << "-"
            << t_last << " s";
          rejected->push_back(m.str());
        }
        continue;
      }
      const int n = o.samples_per_cycle;
      Eigen::VectorXd tq(n);
      for (int i = 0; i < n; ++i) tq(i) = c.start + c.duration() * i / n;
      MlcmGroup g;
      g.label = label;
      g.period_s = c.duration();
      g.speed_ms = progression_speed(k, c.start, c.end);
      {
        const auto it = t.metadata.find(side == io::Side::kLeft ? "leg_length_left_m" : "leg_length_right_m");
        if (it != t.metadata.end() && std::isfinite(it->second) && it->second >= 0.2 && it->second <= 2)
          g.leg_length_m = it->second;
      }
      g.hip_rad = interpolate(t.time, hip.values, tq);
      g.knee_rad = interpolate(t.time, knee.values, tq);
      out.push_back(std::move(g));
    }
  }
  return out;
}

}  // namespace tandem::fit
