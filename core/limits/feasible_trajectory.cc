#include "core/limits/feasible_trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace mimic {
namespace {

constexpr double kActiveFraction = 1e-6;  // of a row's half-width: the row counts as active
constexpr double kStepToBoundary = 0.995;  // fraction of the largest step that keeps s, z > 0
constexpr double kMuFloor = 0.01;          // the centring target's floor, as a fraction of the tolerance

enum class Family { kPosition, kVelocity, kAcceleration, kBraking };

constexpr int kBrakingChords = 6;  // chords of the braking envelope over [0, vmax] (file comment)

// One constraint row (file comment) as the solver uses it, scaled to -1 <= g(q) <= 1:
//   g(q) = (c0 q_i + c1 q_{i-1} + c2 q_{i-2} - mid) / half
// The documented row is c . q in [mid - half, mid + half].
struct Row {
  int i;                   // the frame (highest column)
  double c0, c1, c2;       // coefficients on q_i, q_{i-1}, q_{i-2}, already divided by half
  double mid_over_half;    // mid / half
  double half;             // rad
  Family family;
};

// The rows of one joint (file comment), in the order position, velocity, acceleration, braking.
std::vector<Row> BuildRows(std::span<const double> t, const FeasibleLimits& lim, const FeasibleOptions& opt) {
  const int n = static_cast<int>(t.size());
  const double vmax = lim.velocity * (1.0 - opt.margin);
  const double amax = lim.acceleration * (1.0 - opt.margin);
  std::vector<Row> rows;
  rows.reserve(3 * static_cast<size_t>(n));
  const double pos_mid = 0.5 * (lim.lower + lim.upper), pos_half = 0.5 * (lim.upper - lim.lower);
  for (int i = 0; i < n; ++i) rows.push_back({i, 1.0 / pos_half, 0.0, 0.0, pos_mid / pos_half, pos_half, Family::kPosition});
  for (int i = 1; i < n; ++i) {
    const double half = vmax * (t[i] - t[i - 1]);
    rows.push_back({i, 1.0 / half, -1.0 / half, 0.0, 0.0, half, Family::kVelocity});
  }
  if (amax > 0.0) {
    if (opt.from_rest && n >= 2) {
      const double h = t[1] - t[0];
      const double half = amax * h * h;
      rows.push_back({1, 1.0 / half, -1.0 / half, 0.0, 0.0, half, Family::kAcceleration});
    }
    for (int i = 2; i < n; ++i) {
      const double h = t[i] - t[i - 1], rho = h / (t[i - 1] - t[i - 2]);
      const double half = amax * h * h;
      rows.push_back({i, 1.0 / half, -(1.0 + rho) / half, rho / half, 0.0, half, Family::kAcceleration});
    }
  }
  if (opt.braking && amax > 0.0) {
    // towards the upper limit: q_i + l_k(v_i) <= upper, l_k the chord of v^2 / (2 amax) over
    // [v_k, v_k+1]: l_k(v) = ((v_k + v_k+1) v - v_k v_k+1) / (2 amax); mirrored at the lower limit.
    // The other side of each row, never reached (|v| <= vmax, q >= lower), keeps the rows two-sided.
    for (int i = 1; i < n; ++i) {
      const double h = t[i] - t[i - 1];
      for (int k = 0; k < kBrakingChords; ++k) {
        const double va = vmax * k / kBrakingChords, vb = vmax * (k + 1) / kBrakingChords;
        const double slope = (va + vb) / (2.0 * amax * h), offset = va * vb / (2.0 * amax);
        // the row dir ((1 + slope) q_i - slope q_{i-1}) <= u; its value is never below u - reach
        // for q inside the position limits and |v| <= vmax, so the lower side u - 2 reach is slack
        const double reach = (lim.upper - lim.lower) + (va + vb) * vmax / (2.0 * amax) + offset;
        for (const double dir : {1.0, -1.0}) {
          // dir = 1: towards the upper limit; dir = -1: the mirror, towards the lower one
          const double u = dir > 0 ? lim.upper + offset : -lim.lower + offset;
          const double l = u - 2.0 * reach;
          const double mid = 0.5 * (u + l), half = 0.5 * (u - l);
          rows.push_back({i, dir * (1.0 + slope) / half, -dir * slope / half, 0.0, mid / half, half, Family::kBraking});
        }
      }
    }
  }
  return rows;
}

// out = A x (the rows' linear part, no offset).
void Apply(const std::vector<Row>& rows, const Eigen::VectorXd& x, Eigen::VectorXd& out) {
  for (size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    double v = r.c0 * x[r.i];
    if (r.c1 != 0.0) v += r.c1 * x[r.i - 1];
    if (r.c2 != 0.0) v += r.c2 * x[r.i - 2];
    out[static_cast<Eigen::Index>(k)] = v;
  }
}

// g(q) of every row.
void Evaluate(const std::vector<Row>& rows, const Eigen::VectorXd& q, Eigen::VectorXd& g) {
  Apply(rows, q, g);
  for (size_t k = 0; k < rows.size(); ++k) g[static_cast<Eigen::Index>(k)] -= rows[k].mid_over_half;
}

// out += A^T y (A: the rows' scaled coefficients).
void AddTransposed(const std::vector<Row>& rows, const Eigen::VectorXd& y, Eigen::VectorXd& out) {
  for (size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    const double yk = y[static_cast<Eigen::Index>(k)];
    out[r.i] += r.c0 * yk;
    if (r.c1 != 0.0) out[r.i - 1] += r.c1 * yk;
    if (r.c2 != 0.0) out[r.i - 2] += r.c2 * yk;
  }
}

// The primal-dual interior-point solver of one joint's QP (file comment), with the scaled rows
//   minimise 1/2 |q - p|^2  subject to  -1 <= g(q) = A q - b <= 1,
// slacks s_l = g + 1 >= 0, s_u = 1 - g >= 0, multipliers z_l, z_u >= 0:
//   r_d = q - p - A^T (z_l - z_u) = 0,  r_l = g + 1 - s_l = 0,  r_u = 1 - g - s_u = 0,
//   s_l z_l = s_u z_u = 0.
// The Newton step eliminates the slacks and multipliers:
//   (I + A^T (W_l + W_u) A) dq = -r_d - A^T [(r_cl + Z_l r_l) / s_l - (r_cu + Z_u r_u) / s_u],
//   W = z / s, r_c the complementarity residual of the step (Mehrotra's predictor, then corrector).
// The centring target stays above kMuFloor times the tolerance: driving s z further to 0 only grows
// W, and with it the rounding of the step, until the stationarity residual rises again.
class InteriorPoint {
 public:
  InteriorPoint(const std::vector<Row>& rows, std::span<const double> p)
      : rows_(rows), n_(static_cast<Eigen::Index>(p.size())), m_(static_cast<Eigen::Index>(rows.size())) {
    p_ = Eigen::Map<const Eigen::VectorXd>(p.data(), n_);
    // the pentadiagonal lower triangle of I + A^T W A: column j holds rows j, j+1, j+2
    std::vector<Eigen::Triplet<double>> pattern;
    for (Eigen::Index j = 0; j < n_; ++j)
      for (Eigen::Index d = 0; d <= 2 && j + d < n_; ++d) pattern.emplace_back(j + d, j, 1.0);
    M_.resize(n_, n_);
    M_.setFromTriplets(pattern.begin(), pattern.end());
    M_.makeCompressed();
    ldlt_.analyzePattern(M_);
    band_.assign(3, Eigen::VectorXd::Zero(n_));
  }

  // Runs to the tolerance; returns the iterations taken. Throws FeasibleSolveError.
  int Solve(const FeasibleLimits& lim, const FeasibleOptions& opt) {
    const Eigen::Index n = n_, m = m_;
    // start: the input clamped into the position limits, the slacks at 1 (mid-row), the multipliers
    // at the largest clamping (or 1e-2 rad)
    q_ = p_.cwiseMax(lim.lower).cwiseMin(lim.upper);
    sl_.setOnes(m);
    su_.setOnes(m);
    const double z0 = std::max(1e-2, (p_ - q_).cwiseAbs().maxCoeff());
    zl_.setConstant(m, z0);
    zu_.setConstant(m, z0);
    g_.resize(m);
    Eigen::VectorXd rd(n), rl(m), ru(m), rcl(m), rcu(m), w(m), rhs(n), dq(n), dsl(m), dsu(m), dzl(m), dzu(m), t(m);
    Eigen::VectorXd half(m);
    for (Eigen::Index k = 0; k < m; ++k) half[k] = rows_[static_cast<size_t>(k)].half;

    for (int iter = 0; iter < opt.max_iterations; ++iter) {
      // residuals
      Evaluate(rows_, q_, g_);
      rd = q_ - p_;
      t = zu_ - zl_;
      AddTransposed(rows_, t, rd);
      rl = g_.array() + 1.0 - sl_.array();
      ru = 1.0 - g_.array() - su_.array();
      const double comp = std::max((sl_.array() * zl_.array()).maxCoeff(), (su_.array() * zu_.array()).maxCoeff());
      const double primal = std::max((rl.array().abs() * half.array()).maxCoeff(),
                                     (ru.array().abs() * half.array()).maxCoeff());
      residual_ = std::max({rd.cwiseAbs().maxCoeff(), primal, comp});
      if (residual_ <= opt.tolerance) return iter;
      const double mu = (sl_.dot(zl_) + su_.dot(zu_)) / static_cast<double>(2 * m);

      // factorise I + A^T W A
      w = zl_.cwiseQuotient(sl_) + zu_.cwiseQuotient(su_);
      if (!Factorise(w)) break;  // the system lost its accuracy before the tolerance

      // predictor (affine scaling): r_c = s z
      rcl = sl_.cwiseProduct(zl_);
      rcu = su_.cwiseProduct(zu_);
      Direction(rd, rl, ru, rcl, rcu, rhs, dq, dsl, dsu, dzl, dzu);
      const double a_aff = std::min(1.0, StepLength(dsl, dsu, dzl, dzu));
      const double mu_aff = ((sl_ + a_aff * dsl).dot(zl_ + a_aff * dzl) + (su_ + a_aff * dsu).dot(zu_ + a_aff * dzu)) /
                            static_cast<double>(2 * m);
      // the centring target, never below what the tolerance asks: a smaller one only makes W larger
      // and the step less accurate
      const double target = std::max(std::pow(mu_aff / mu, 3) * mu, kMuFloor * opt.tolerance);

      // corrector: r_c = s z + ds_aff dz_aff - target
      rcl = (sl_.array() * zl_.array() + dsl.array() * dzl.array() - target).matrix();
      rcu = (su_.array() * zu_.array() + dsu.array() * dzu.array() - target).matrix();
      Direction(rd, rl, ru, rcl, rcu, rhs, dq, dsl, dsu, dzl, dzu);
      const double a = std::min(1.0, kStepToBoundary * StepLength(dsl, dsu, dzl, dzu));
      q_ += a * dq;
      sl_ += a * dsl;
      su_ += a * dsu;
      zl_ += a * dzl;
      zu_ += a * dzu;
    }
    char what[160];
    std::snprintf(what, sizeof(what), "the interior-point solver stopped at a KKT residual of %.3g rad, above the tolerance %.3g rad",
                  residual_, opt.tolerance);
    throw FeasibleSolveError(what);
  }

  const Eigen::VectorXd& p() const { return p_; }
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& zl() const { return zl_; }
  const Eigen::VectorXd& zu() const { return zu_; }
  const Eigen::VectorXd& sl() const { return sl_; }
  const Eigen::VectorXd& su() const { return su_; }

 private:
  // Fills the band of I + A^T diag(w) A into M_ and factorises it; false when that fails.
  bool Factorise(const Eigen::VectorXd& w) {
    for (auto& b : band_) b.setZero();
    band_[0].setOnes();
    for (size_t k = 0; k < rows_.size(); ++k) {
      const Row& r = rows_[k];
      const double wk = w[static_cast<Eigen::Index>(k)];
      const double c[3] = {r.c0, r.c1, r.c2};
      // entry (i - a, i - b) for a >= b: the lower triangle, column i - a, offset a - b
      for (int a = 0; a < 3; ++a) {
        if (c[a] == 0.0) continue;
        for (int b = 0; b <= a; ++b) {
          if (c[b] == 0.0) continue;
          band_[static_cast<size_t>(a - b)][r.i - a] += wk * c[a] * c[b];
        }
      }
    }
    double* values = M_.valuePtr();
    const int* outer = M_.outerIndexPtr();
    for (Eigen::Index j = 0; j < n_; ++j)
      for (Eigen::Index d = 0; d <= 2 && j + d < n_; ++d) values[outer[j] + d] = band_[static_cast<size_t>(d)][j];
    ldlt_.factorize(M_);
    return ldlt_.info() == Eigen::Success;
  }

  // The Newton direction for the residuals and the complementarity right-hand sides r_c.
  void Direction(const Eigen::VectorXd& rd, const Eigen::VectorXd& rl, const Eigen::VectorXd& ru,
                 const Eigen::VectorXd& rcl, const Eigen::VectorXd& rcu, Eigen::VectorXd& rhs, Eigen::VectorXd& dq,
                 Eigen::VectorXd& dsl, Eigen::VectorXd& dsu, Eigen::VectorXd& dzl, Eigen::VectorXd& dzu) {
    // y = (r_cl + Z_l r_l) / s_l - (r_cu + Z_u r_u) / s_u;  rhs = -r_d - A^T y
    dzl = ((rcl.array() + zl_.array() * rl.array()) / sl_.array() -
           (rcu.array() + zu_.array() * ru.array()) / su_.array()).matrix();
    rhs = -rd;
    AddTransposed(rows_, -dzl, rhs);
    dq = ldlt_.solve(rhs);
    // back-substitution: ds_l = A dq + r_l, ds_u = -A dq + r_u, dz = -(r_c + Z ds) / s
    Apply(rows_, dq, dsl);
    dsu = -dsl + ru;
    dsl += rl;
    dzl = -((rcl.array() + zl_.array() * dsl.array()) / sl_.array()).matrix();
    dzu = -((rcu.array() + zu_.array() * dsu.array()) / su_.array()).matrix();
  }

  // The largest step in [0, 1/kStepToBoundary] keeping s and z nonnegative.
  double StepLength(const Eigen::VectorXd& dsl, const Eigen::VectorXd& dsu, const Eigen::VectorXd& dzl,
                    const Eigen::VectorXd& dzu) const {
    double a = 1.0 / kStepToBoundary;
    auto limit = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& dx) {
      for (Eigen::Index k = 0; k < x.size(); ++k)
        if (dx[k] < 0.0) a = std::min(a, -x[k] / dx[k]);
    };
    limit(sl_, dsl);
    limit(su_, dsu);
    limit(zl_, dzl);
    limit(zu_, dzu);
    return a;
  }

  const std::vector<Row>& rows_;
  Eigen::Index n_, m_;
  Eigen::VectorXd p_, q_, sl_, su_, zl_, zu_, g_;
  Eigen::SparseMatrix<double> M_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>> ldlt_;
  double residual_ = INFINITY;  // the largest KKT residual of the current iterate (rad)
  std::vector<Eigen::VectorXd> band_;  // the diagonal and the two sub-diagonals of I + A^T W A
};

// Polishing: the interior point's iterate tells which rows are active and at which side (z > s).
// The least squares with those rows as equalities is solved exactly,
//   min 1/2 |q - p|^2  subject to  g_S(q) = side_S:   q = p - A_S^T nu,  A_S A_S^T nu = A_S p - b_S
// (A_S A_S^T is banded: rows sorted by frame meet only within two frames; a small regularisation
// with iterative refinement copes with dependent rows), and the guess corrected as a primal-dual
// active-set method does: a row whose multiplier has the wrong sign leaves the set, a row the
// solution breaks joins it at the side it breaks. When a round changes nothing, the solution
// satisfies the KKT conditions (inside every row within kPolishSlack rad, each nu of its side's
// sign: nu >= 0 at an upper side, <= 0 at a lower one) and is the optimum to rounding. False (and
// nothing changed) when kPolishRounds do not get there.
constexpr double kPolishSlack = 1e-12;          // rad
constexpr double kPolishRegularisation = 1e-9;  // added to the diagonal of A_S A_S^T (scaled rows)
constexpr int kPolishRefinements = 8;
constexpr int kPolishRounds = 20;

bool Polish(const std::vector<Row>& rows, const Eigen::VectorXd& p, const Eigen::VectorXd& sl,
            const Eigen::VectorXd& su, const Eigen::VectorXd& zl, const Eigen::VectorXd& zu, Eigen::VectorXd& q,
            Eigen::VectorXd& zl_out, Eigen::VectorXd& zu_out) {
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  // the guess: -1 at the lower side, +1 at the upper, 0 inactive
  std::vector<signed char> side(static_cast<size_t>(m), 0);
  for (Eigen::Index k = 0; k < m; ++k) side[static_cast<size_t>(k)] = zl[k] > sl[k] ? -1 : zu[k] > su[k] ? 1 : 0;
  // the rows sorted by frame (the band order)
  std::vector<Eigen::Index> order(static_cast<size_t>(m));
  for (Eigen::Index k = 0; k < m; ++k) order[static_cast<size_t>(k)] = k;
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
    return rows[static_cast<size_t>(a)].i < rows[static_cast<size_t>(b)].i;
  });
  auto coef = [&](const Row& r, int col) {
    const int d = r.i - col;
    return d == 0 ? r.c0 : d == 1 ? r.c1 : d == 2 ? r.c2 : 0.0;
  };
  std::vector<Eigen::Index> active;
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd qp, nu, g(m);
  for (int round = 0; round < kPolishRounds; ++round) {
    active.clear();
    for (Eigen::Index k : order)
      if (side[static_cast<size_t>(k)] != 0) active.push_back(k);
    const Eigen::Index na = static_cast<Eigen::Index>(active.size());
    // A_S A_S^T (lower triangle) and A_S p - b_S
    entries.clear();
    Eigen::VectorXd rhs(na);
    for (Eigen::Index s = 0; s < na; ++s) {
      const Row& r = rows[static_cast<size_t>(active[static_cast<size_t>(s)])];
      rhs[s] = r.c0 * p[r.i] + (r.c1 != 0.0 ? r.c1 * p[r.i - 1] : 0.0) + (r.c2 != 0.0 ? r.c2 * p[r.i - 2] : 0.0) -
               (side[static_cast<size_t>(active[static_cast<size_t>(s)])] + r.mid_over_half);
      for (Eigen::Index t = s; t < na; ++t) {
        const Row& rt = rows[static_cast<size_t>(active[static_cast<size_t>(t)])];
        if (rt.i - r.i > 2) break;
        double dot = 0.0;
        for (int col = rt.i - 2; col <= r.i; ++col) dot += coef(r, col) * coef(rt, col);
        entries.emplace_back(t, s, t == s ? dot + kPolishRegularisation : dot);
      }
    }
    Eigen::SparseMatrix<double> Br(na, na);
    Br.setFromTriplets(entries.begin(), entries.end());
    nu.setZero(na);
    if (na > 0) {
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>> ldlt(Br);
      if (ldlt.info() != Eigen::Success) return false;
      // refinement on the unregularised system A_S A_S^T nu = rhs
      for (int refine = 0; refine < kPolishRefinements; ++refine) {
        Eigen::VectorXd residual = rhs - Br.selfadjointView<Eigen::Lower>() * nu + kPolishRegularisation * nu;
        nu += ldlt.solve(residual);
      }
      if (!nu.allFinite()) return false;
    }
    // q = p - A_S^T nu
    qp = p;
    for (Eigen::Index s = 0; s < na; ++s) {
      const Row& r = rows[static_cast<size_t>(active[static_cast<size_t>(s)])];
      qp[r.i] -= r.c0 * nu[s];
      if (r.c1 != 0.0) qp[r.i - 1] -= r.c1 * nu[s];
      if (r.c2 != 0.0) qp[r.i - 2] -= r.c2 * nu[s];
    }
    // the KKT conditions: multipliers of the wrong sign leave, broken rows join
    bool changed = false;
    for (Eigen::Index s = 0; s < na; ++s) {
      const Eigen::Index k = active[static_cast<size_t>(s)];
      if (side[static_cast<size_t>(k)] * nu[s] < -kPolishSlack) {
        side[static_cast<size_t>(k)] = 0;
        changed = true;
      }
    }
    Evaluate(rows, qp, g);
    for (Eigen::Index k = 0; k < m; ++k) {
      if (side[static_cast<size_t>(k)] == 0 && (std::abs(g[k]) - 1.0) * rows[static_cast<size_t>(k)].half > kPolishSlack) {
        side[static_cast<size_t>(k)] = g[k] > 0.0 ? 1 : -1;
        changed = true;
      }
    }
    if (changed) continue;
    // a fixed point: every active row's multiplier has its sign; the active rows are met by
    // construction and the others hold
    for (Eigen::Index k = 0; k < m; ++k)
      if ((std::abs(g[k]) - 1.0) * rows[static_cast<size_t>(k)].half > kPolishSlack) return false;
    q = qp;
    zl_out.setZero(m);
    zu_out.setZero(m);
    for (Eigen::Index s = 0; s < na; ++s) {
      const Eigen::Index k = active[static_cast<size_t>(s)];
      const double z = std::max(0.0, side[static_cast<size_t>(k)] * nu[s]);
      (side[static_cast<size_t>(k)] > 0 ? zu_out[k] : zl_out[k]) = z;
    }
    return true;
  }
  return false;
}

}  // namespace

void FeasibleLimits::Validate() const {
  auto check = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw std::invalid_argument(std::string("FeasibleLimits.") + field + ": " + what);
  };
  check(std::isfinite(lower) && std::isfinite(upper), "lower/upper", "must be finite");
  check(upper > lower, "upper", "must be above lower (" + std::to_string(lower) + " rad)");
  check(std::isfinite(velocity) && velocity > 0.0, "velocity", "must be positive and finite");
  check(std::isfinite(acceleration) && acceleration >= 0.0, "acceleration", "must be >= 0 and finite (0: none)");
}

void FeasibleOptions::Validate() const {
  auto check = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw std::invalid_argument(std::string("FeasibleOptions.") + field + ": " + what);
  };
  check(std::isfinite(margin) && margin >= 0.0 && margin < 0.1, "margin", "expected [0, 0.1)");
  check(std::isfinite(tolerance) && tolerance >= 1e-14 && tolerance <= 1e-2, "tolerance", "expected [1e-14, 1e-2] rad");
  check(max_iterations >= 1, "max_iterations", "expected >= 1");
}

FeasibleJoint SolveFeasibleJoint(std::span<const double> time, std::span<const double> p,
                                 const FeasibleLimits& limits, const FeasibleOptions& options) {
  limits.Validate();
  options.Validate();
  if (time.empty()) throw std::invalid_argument("SolveFeasibleJoint: no frames");
  if (p.size() != time.size())
    throw std::invalid_argument("SolveFeasibleJoint: " + std::to_string(p.size()) + " angles for " +
                                std::to_string(time.size()) + " frame times");
  for (size_t i = 0; i < time.size(); ++i) {
    if (!std::isfinite(time[i])) throw std::invalid_argument("SolveFeasibleJoint: time of frame " + std::to_string(i) + " is not finite");
    if (!std::isfinite(p[i])) throw std::invalid_argument("SolveFeasibleJoint: angle of frame " + std::to_string(i) + " is not finite");
    if (i > 0 && !(time[i] > time[i - 1]))
      throw std::invalid_argument("SolveFeasibleJoint: time of frame " + std::to_string(i) +
                                  " does not increase on the previous frame");
  }
  const std::vector<Row> rows = BuildRows(time, limits, options);
  const Eigen::Index n = static_cast<Eigen::Index>(p.size()), m = static_cast<Eigen::Index>(rows.size());
  const Eigen::Map<const Eigen::VectorXd> pv(p.data(), n);

  FeasibleJoint out;
  Eigen::VectorXd q, zl = Eigen::VectorXd::Zero(m), zu = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd g(m);
  Evaluate(rows, pv, g);
  if (g.cwiseAbs().maxCoeff() <= 1.0) {
    // the input satisfies every row: it is the optimum
    q = pv;
  } else {
    InteriorPoint ip(rows, p);
    out.iterations = ip.Solve(limits, options);
    q = ip.q();
    zl = ip.zl();
    zu = ip.zu();
    out.polished = options.polish && Polish(rows, ip.p(), ip.sl(), ip.su(), ip.zl(), ip.zu(), q, zl, zu);
    q = q.cwiseMax(limits.lower).cwiseMin(limits.upper);
    Evaluate(rows, q, g);
  }

  // the result, the multipliers of the documented (unscaled) rows, the active rows
  out.q.assign(q.data(), q.data() + n);
  for (Eigen::Index k = 0; k < m; ++k) {
    const Row& r = rows[static_cast<size_t>(k)];
    FeasibleMultipliers& fam = r.family == Family::kPosition       ? out.position
                               : r.family == Family::kVelocity     ? out.velocity
                               : r.family == Family::kAcceleration ? out.acceleration
                                                                   : out.braking;
    fam.lower.push_back(zl[k] / r.half);
    fam.upper.push_back(zu[k] / r.half);
    if (1.0 - std::abs(g[k]) <= kActiveFraction) {
      (r.family == Family::kPosition       ? out.active_position
       : r.family == Family::kVelocity     ? out.active_velocity
       : r.family == Family::kAcceleration ? out.active_acceleration
                                           : out.active_braking) += 1;
    }
  }
  const Eigen::VectorXd e = q - pv;
  out.rms = std::sqrt(e.squaredNorm() / static_cast<double>(n));
  out.max = e.cwiseAbs().maxCoeff();
  return out;
}

FeasibleTrajectory SolveFeasibleTrajectory(const KinematicModel& db, std::span<const double> time,
                                           const std::vector<Eigen::VectorXd>& theta, const FeasibleOptions& options) {
  const int nj = db.num_joints();
  if (theta.size() != time.size())
    throw std::invalid_argument("SolveFeasibleTrajectory: " + std::to_string(theta.size()) + " frames of angles for " +
                                std::to_string(time.size()) + " frame times");
  for (size_t f = 0; f < theta.size(); ++f)
    if (theta[f].size() != nj)
      throw std::invalid_argument("SolveFeasibleTrajectory: frame " + std::to_string(f) + " has " +
                                  std::to_string(theta[f].size()) + " angles, expected " + std::to_string(nj));
  FeasibleTrajectory out;
  out.theta = theta;
  std::vector<double> p(time.size());
  double sum_sq = 0.0;
  size_t count = 0;
  for (int j = 0; j < nj; ++j) {
    const Joint& joint = db.joint(j);
    for (size_t f = 0; f < theta.size(); ++f) p[f] = theta[f][j];
    try {
      out.joints.push_back(SolveFeasibleJoint(time, p, FeasibleLimits::Of(joint), options));
    } catch (const FeasibleSolveError& e) {
      throw FeasibleSolveError("joint " + joint.name + ": " + e.what());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("joint " + joint.name + ": " + e.what());
    }
    const FeasibleJoint& r = out.joints.back();
    for (size_t f = 0; f < theta.size(); ++f) out.theta[f][j] = r.q[f];
    if (joint.mocap) {
      out.mocap.push_back(j);
      sum_sq += r.rms * r.rms * static_cast<double>(time.size());
      count += time.size();
      out.max = std::max(out.max, r.max);
    }
  }
  out.rms = count ? std::sqrt(sum_sq / static_cast<double>(count)) : 0.0;
  return out;
}

}  // namespace mimic
