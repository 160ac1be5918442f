#include "tandem/eval/offline.hpp"

#include <stdexcept>

namespace tandem::eval {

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

}  // namespace tandem::eval
