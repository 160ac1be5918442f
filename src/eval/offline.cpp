#include "tandem/eval/offline.hpp"

#include <stdexcept>

#include "tandem/eval/clme_training.hpp"
#include "tandem/fit/clme_fit.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/table.hpp"

namespace tandem::eval {

SagittalTrial sagittal_trial_from_csv(const std::string& path, const std::string& sound) {
  if (sound != "l" && sound != "r") throw std::invalid_argument("sagittal_trial_from_csv: sound side must be l or r");
  const std::string other = sound == "l" ? "r" : "l";
  const io::Table tb = io::read_table(path);
  const double d2r = kPi<double> / 180.0;
  SagittalTrial tr;
  tr.name = path.substr(path.find_last_of('/') + 1) + " " + sound + "->" + other;
  tr.t = tb.column("time_s");
  tr.H.resize(tb.rows(), 4);
  tr.H.col(0) = tb.column("hip_flexion_" + sound + "_deg") * d2r;
  tr.H.col(1) = tb.column("knee_flexion_" + sound + "_deg") * d2r;
  tr.H.col(2) = fit::derivative(tr.t, tr.H.col(0));
  tr.H.col(3) = fit::derivative(tr.t, tr.H.col(1));
  tr.P.resize(tb.rows(), 2);
  tr.P.col(0) = tb.column("knee_flexion_" + other + "_deg") * d2r;
  tr.P.col(1) = fit::derivative(tr.t, tr.P.col(0));
  return tr;
}

void stack_trials(const std::vector<SagittalTrial>& trials, Eigen::MatrixXd& H, Eigen::MatrixXd& P) {
  Eigen::Index n = 0;
  for (const SagittalTrial& t : trials) n += t.t.size();
  H.resize(n, 4);
  P.resize(n, 2);
  n = 0;
  for (const SagittalTrial& t : trials) {
    H.middleRows(n, t.t.size()) = t.H;
    P.middleRows(n, t.t.size()) = t.P;
    n += t.t.size();
  }
}

template <typename S>
ClmeOfflineResult run_clme_offline(const ClmeParams<S>& p, const Eigen::VectorXd& t, const Eigen::MatrixXd& H) {
  const ClmeMapping<S>& m = p.mapping;
  if (H.cols() != m.inputs()) throw std::invalid_argument("run_clme_offline: wrong number of input columns");
  if (H.rows() != t.size()) throw std::invalid_argument("run_clme_offline: time and data lengths differ");
  const Eigen::Index N = t.size();
  const int n = m.n_human, np = m.n_prosthetic;
  ClmeOfflineResult r;
  r.t = t;
  r.raw.resize(N, m.outputs());
  r.filtered.resize(N, 2 * np);
  r.faults.resize(N);
  ClmeState<S> st;
  RegInVec<S> u(m.inputs());
  RegOutVec<S> y(m.outputs());
  for (Eigen::Index i = 0; i < N; ++i) {
    Sample<S> in;
    in.t = S(t(i));
    in.seq = static_cast<std::uint32_t>(i);
    for (int j = 0; j < n; ++j) {
      in.human_angle[j] = S(H(i, j));
      in.human_velocity[j] = S(H(i, n + j));
      if (m.input_order == 3) in.human_accel[j] = S(H(i, 2 * n + j));
    }
    const ClmeEstimate<S> e = clme_estimate(p, st, in);
    u = H.row(i).transpose().template cast<S>();
    clme_regress(m, u, y);
    r.raw.row(i) = y.transpose().template cast<double>();
    for (int j = 0; j < np; ++j) {
      r.filtered(i, j) = double(e.angle[j]);
      r.filtered(i, np + j) = double(e.velocity[j]);
    }
    r.faults(i) = static_cast<int>(e.faults);
  }
  return r;
}

template ClmeOfflineResult run_clme_offline<float>(const ClmeParams<float>&, const Eigen::VectorXd&, const Eigen::MatrixXd&);
template ClmeOfflineResult run_clme_offline<double>(const ClmeParams<double>&, const Eigen::VectorXd&,
                                                    const Eigen::MatrixXd&);

ClmeOfflineErrors clme_offline_errors(const ClmeParams<double>& p, const SagittalTrial& t) {
  const ClmeOfflineResult r = run_clme_offline(p, t.t, t.H);
  const double r2d = 180.0 / kPi<double>;
  return {fit::rmse(r.raw.col(0), t.P.col(0)) * r2d, fit::rmse(r.filtered.col(0), t.P.col(0)) * r2d,
          fit::rmse(r.filtered.col(1), t.P.col(1)) * r2d, static_cast<int>((r.faults.array() != 0).count())};
}

ClmeParams<double> fit_clme_on(const std::vector<SagittalTrial>& train, const ClmeParams<double>& preset) {
  Eigen::MatrixXd H, P;
  stack_trials(train, H, P);
  // the fitted file of tandem fit clme: the fitted mapping and residual covariance, the preset's other fields
  return clme_params_from_fit(preset, fit::fit_clme(H, P, 2, 2, 1, 2));
}

ClmeOfflineComparison compare_clme_offline(const ClmeParams<double>& preset,
                                           const std::vector<std::vector<SagittalTrial>>& per_file) {
  ClmeOfflineComparison c;
  for (const auto& f : per_file)
    for (const auto& t : f) c.preset.push_back({t.name, t.t.size(), clme_offline_errors(preset, t)});
  for (std::size_t i = 0; i < per_file.size() && per_file.size() > 1; ++i) {
    std::vector<SagittalTrial> train;
    for (std::size_t j = 0; j < per_file.size(); ++j)
      if (j != i) train.insert(train.end(), per_file[j].begin(), per_file[j].end());
    const ClmeParams<double> p = fit_clme_on(train, preset);
    for (const auto& t : per_file[i]) c.leave_one_file_out.push_back({t.name, t.t.size(), clme_offline_errors(p, t)});
  }
  return c;
}

}  // namespace tandem::eval
