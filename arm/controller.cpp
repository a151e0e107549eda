#include "arm/controller.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/check.hpp"
#include "core/target_clones.hpp"

namespace xcsfarm::arm {

JacobianInverse pseudoinverse(const Jacobian& jacobian, const PseudoinverseOptions& options) {
  const Eigen::Matrix3d jjt = jacobian * jacobian.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(jjt);
  const Eigen::Vector3d lambda = eigen.eigenvalues().cwiseMax(0.0);  // ascending
  const double sigma_max = std::sqrt(lambda[2]);
  const double cutoff = std::max(options.absolute_cutoff, options.relative_cutoff * sigma_max);
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const double sigma = std::sqrt(lambda[k]);
    if (options.damping > 0) {
      if (sigma_max > options.absolute_cutoff) {
        w[k] = 1.0 / (lambda[k] + options.damping * options.damping);
      }
    } else if (sigma > cutoff) {
      w[k] = 1.0 / lambda[k];
    }
  }
  const Eigen::Matrix3d& u = eigen.eigenvectors();
  const Eigen::Matrix3d inner = u * w.asDiagonal() * u.transpose();
  return jacobian.transpose() * inner;
}

namespace {

// The two-joint closed form's analysis (J 3 x 2): J J^T is singular, so it goes through the 2 x 2
// B = J^T J (+ mu^2 I): J^+ = B^-1 J^T when neither singular value is cut, and the damped J^T
// (J J^T + mu^2 I)^-1 = (J^T J + mu^2 I)^-1 J^T. Truncated, the same bounds as the 3 x 3 case
// decide (smallest eigenvalue >= det / ||adj(B)||_F, largest <= trace, a factor 2 to spare);
// returns false where they do not (the 3 x 3 analysis follows).
bool analyse_2(const double* j, const PseudoinverseOptions& options, InverseForm& form) {
  const double* c0 = j;
  const double* c1 = j + 3;
  double b00 = c0[0] * c0[0] + c0[1] * c0[1] + c0[2] * c0[2];
  double b11 = c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2];
  const double b01 = c0[0] * c1[0] + c0[1] * c1[1] + c0[2] * c1[2];
  const double trace_jtj = b00 + b11;  // = trace(J J^T) >= lambda_max >= trace / 2
  const double abs2 = options.absolute_cutoff * options.absolute_cutoff;
  if (trace_jtj < 0.5 * abs2) {
    form.path = InverseForm::kAllCut;  // every singular value is cut, as in pseudoinverse()
    return true;
  }
  double threshold = 0.0;
  if (options.damping > 0) {
    // B >= mu^2 I is positive definite: its adjugate solve is as accurate as its conditioning
    // allows (the eigen path is not: it gives J J^T's zero eigenvalue the weight 1 / mu^2), so
    // only sigma_max > absolute_cutoff must be certain (lambda_max >= trace / 2).
    const double mu2 = options.damping * options.damping;
    b00 += mu2;
    b11 += mu2;
    threshold = trace_jtj >= 6.0 * abs2 ? 0.0 : -1.0;
  } else {
    const double rel2 = options.relative_cutoff * options.relative_cutoff;
    threshold = std::max(abs2, rel2 * trace_jtj);
  }
  const double det = b00 * b11 - b01 * b01;
  const double adj_f2 = b00 * b00 + b11 * b11 + 2 * b01 * b01;
  if (!(threshold >= 0 && det > 0 && det * det > 4 * threshold * threshold * adj_f2)) return false;
  // (With threshold 0, det > 0 alone decides: B is positive definite.)
  form.path = InverseForm::kClosed2;
  form.c[0] = b00;
  form.c[1] = b11;
  form.c[2] = b01;
  form.inv = 1.0 / det;
  return true;
}

// J^+ v for J (3 x n, column-major at `j`), as pseudoinverse() defines it. Closed form where that
// definition reduces to J^T (J J^T + mu^2 I)^-1 (mu = 0 when truncating), i.e. where no singular
// value is cut: B = J J^T (+ mu^2 I) is inverted through its adjugate, which needs B well away
// from singular. Its smallest eigenvalue is 1 / ||B^-1||_2 >= 1 / ||B^-1||_F = det(B) /
// ||adj(B)||_F, and its largest at most trace(B); the fast path is taken only when these bounds
// decide the cut with a factor of 2 to spare, so the choice never rests on rounding. Everything
// else (near-singular or rank-deficient J, the zero Jacobian of an untrained model) goes through
// the eigen-decomposition. Two joints try the 2 x 2 form first. N > 0: the number of joints,
// fixed at compile time; 0: any n.
template <int N>
InverseForm analyse(const double* j, int n_dynamic, const PseudoinverseOptions& options) {
  const int n = N > 0 ? N : n_dynamic;
  InverseForm form;
  if ((N == 0 || N == 2) && n == 2 && analyse_2(j, options, form)) return form;
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0;
  for (int k = 0; k < n; ++k) {
    const double j0 = j[3 * k], j1 = j[3 * k + 1], j2 = j[3 * k + 2];
    a00 += j0 * j0;
    a01 += j0 * j1;
    a02 += j0 * j2;
    a11 += j1 * j1;
    a12 += j1 * j2;
    a22 += j2 * j2;
  }
  const double trace_jjt = a00 + a11 + a22;  // >= lambda_max(J J^T) >= trace / 3
  const double abs2 = options.absolute_cutoff * options.absolute_cutoff;
  if (trace_jjt < 0.5 * abs2) {
    // sigma_max <= absolute_cutoff: every singular value is cut (truncated), and the damped
    // inverse is zero by definition.
    form.path = InverseForm::kAllCut;
    return form;
  }
  double threshold = 0.0;  // lambda_min(B) must exceed this (with the factor 2)
  if (options.damping > 0) {
    const double mu2 = options.damping * options.damping;
    a00 += mu2;
    a11 += mu2;
    a22 += mu2;
    // sigma_max > absolute_cutoff must be certain (lambda_max >= trace / 3); the conditioning bound
    // keeps the adjugate accurate.
    threshold = trace_jjt >= 6.0 * abs2 ? 1e-6 * (trace_jjt + 3 * mu2) : -1.0;
  } else {
    // No singular value at or below max(absolute_cutoff, relative_cutoff * sigma_max).
    const double rel2 = options.relative_cutoff * options.relative_cutoff;
    threshold = std::max(abs2, rel2 * trace_jjt);
  }
  const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22,
               c02 = a01 * a12 - a02 * a11, c11 = a00 * a22 - a02 * a02,
               c12 = a01 * a02 - a00 * a12, c22 = a00 * a11 - a01 * a01;
  const double det = a00 * c00 + a01 * c01 + a02 * c02;
  const double adj_f2 = c00 * c00 + c11 * c11 + c22 * c22 + 2 * (c01 * c01 + c02 * c02 + c12 * c12);
  // det / ||adj||_F > 2 threshold, without dividing (det > 0 is implied). The bound needs an
  // adjugate above rounding: for J J^T of rank <= 1 the computed adj and det are both noise and
  // their ratio means nothing. Every matrix that truly passes has ||adj||_F >= lambda_1 lambda_2 >
  // 2 threshold lambda_1, far above 1e-10 trace^2 for the default cutoffs, so this guard changes
  // no such case.
  const double trace2 = trace_jjt * trace_jjt;
  if (threshold >= 0 && det > 0 && det * det > 4 * threshold * threshold * adj_f2 &&
      adj_f2 > 1e-20 * trace2 * trace2) {
    form.path = InverseForm::kClosed3;
    form.c[0] = c00;
    form.c[1] = c01;
    form.c[2] = c02;
    form.c[3] = c11;
    form.c[4] = c12;
    form.c[5] = c22;
    form.inv = 1.0 / det;
    return form;
  }
  form.path = InverseForm::kEigen;
  return form;
}

// J^+ v by `form` (analyse() of J), into `out` (n entries); `eigen` is pseudoinverse(J) where the
// form's path is kEigen (null: computed here).
template <int N>
void apply(const InverseForm& form, const double* j, int n_dynamic, const Eigen::Vector3d& v,
           const PseudoinverseOptions& options, const JacobianInverse* eigen, double* out) {
  const int n = N > 0 ? N : n_dynamic;
  const double* c = form.c;
  switch (form.path) {
    case InverseForm::kAllCut:
      for (int k = 0; k < n; ++k) out[k] = 0.0;
      return;
    case InverseForm::kClosed2: {
      const double* c0 = j;
      const double* c1 = j + 3;
      const double u0 = c0[0] * v[0] + c0[1] * v[1] + c0[2] * v[2];  // J^T v
      const double u1 = c1[0] * v[0] + c1[1] * v[1] + c1[2] * v[2];
      out[0] = (c[1] * u0 - c[2] * u1) * form.inv;
      out[1] = (c[0] * u1 - c[2] * u0) * form.inv;
      return;
    }
    case InverseForm::kClosed3: {
      const double z0 = (c[0] * v[0] + c[1] * v[1] + c[2] * v[2]) * form.inv;
      const double z1 = (c[1] * v[0] + c[3] * v[1] + c[4] * v[2]) * form.inv;
      const double z2 = (c[2] * v[0] + c[4] * v[1] + c[5] * v[2]) * form.inv;
      for (int k = 0; k < n; ++k) out[k] = j[3 * k] * z0 + j[3 * k + 1] * z1 + j[3 * k + 2] * z2;
      return;
    }
    default: {
      if (eigen != nullptr) {
        Eigen::Map<Eigen::VectorXd>(out, n) = *eigen * v;
        return;
      }
      const Jacobian copy = Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>(j, 3, n);
      Eigen::Map<Eigen::VectorXd>(out, n) = pseudoinverse(copy, options) * v;
    }
  }
}

template <int N>
void apply_pseudoinverse(const double* j, int n_dynamic, const Eigen::Vector3d& v,
                         const PseudoinverseOptions& options, double* out) {
  apply<N>(analyse<N>(j, n_dynamic, options), j, n_dynamic, v, options, nullptr, out);
}

// ---- eight models at a time (the 7-joint arm) ---------------------------------------------------

constexpr int kLanes = 8;
// Eight doubles, one per model, and a lane mask (GCC vector extensions: every operation acts on
// each lane as the scalar operation would, so each lane computes the scalar code's bits).
using Lanes = double __attribute__((vector_size(kLanes * sizeof(double))));
using LaneMask = long __attribute__((vector_size(kLanes * sizeof(long))));

// What the lanes of pinv_lanes7() ended with.
enum LaneState : int { kClosedForm = 0, kAllCut = 1, kEigenPath = 2 };

// For eight models at once, the residual r = xi_dot - J q0 of solve_fixed() and J^+ r as
// apply_pseudoinverse<7>() computes it: the same operations in the same order in each lane, so the
// same bits. jt[e * kLanes + u] is entry e (column-major, e = 3 k + o) of lane u's Jacobian. Out:
// residual[o * kLanes + u], qi[k * kLanes + u] = J^+ r where the closed form applies, the sum of
// the squared entries of J (trace of J J^T) in sum_of_squares[u], and state[u] (LaneState):
// kAllCut means J^+ r = 0, kEigenPath that the caller must take the eigen path.
XCSFARM_CLONES void pinv_lanes7(const double* jt, const double* xi, const double* q0, double abs2,
                                double rel2, double mu2, bool damped, double* residual, double* qi,
                                double* sum_of_squares, int* state) {
  constexpr int n = 7;
  // (No Lanes crosses a function boundary by value: GCC's ABI for them differs between clones.)
  Lanes j[3 * n];
  std::memcpy(j, jt, sizeof j);
  Lanes r0, r1, r2, minus_one, absolute;
  for (int u = 0; u < kLanes; ++u) {
    r0[u] = xi[0];
    r1[u] = xi[1];
    r2[u] = xi[2];
    minus_one[u] = -1.0;
    absolute[u] = abs2;
  }
  for (int k = 0; k < n; ++k) {
    r0 -= j[3 * k] * q0[k];
    r1 -= j[3 * k + 1] * q0[k];
    r2 -= j[3 * k + 2] * q0[k];
  }
  Lanes a00 = {}, a01 = {}, a02 = {}, a11 = {}, a12 = {}, a22 = {};
  for (int k = 0; k < n; ++k) {
    const Lanes j0 = j[3 * k], j1 = j[3 * k + 1], j2 = j[3 * k + 2];
    a00 += j0 * j0;
    a01 += j0 * j1;
    a02 += j0 * j2;
    a11 += j1 * j1;
    a12 += j1 * j2;
    a22 += j2 * j2;
  }
  const Lanes trace_jjt = a00 + a11 + a22;
  const LaneMask cut = trace_jjt < 0.5 * abs2;
  Lanes threshold;
  if (damped) {
    a00 += mu2;
    a11 += mu2;
    a22 += mu2;
    const Lanes scaled = 1e-6 * (trace_jjt + 3 * mu2);
    threshold = trace_jjt >= 6.0 * abs2 ? scaled : minus_one;
  } else {
    const Lanes relative = rel2 * trace_jjt;
    threshold = abs2 < relative ? relative : absolute;  // std::max(abs2, relative)
  }
  const Lanes c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22, c02 = a01 * a12 - a02 * a11,
              c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12, c22 = a00 * a11 - a01 * a01;
  const Lanes det = a00 * c00 + a01 * c01 + a02 * c02;
  const Lanes adj_f2 = c00 * c00 + c11 * c11 + c22 * c22 + 2 * (c01 * c01 + c02 * c02 + c12 * c12);
  const Lanes trace2 = trace_jjt * trace_jjt;
  const LaneMask fast = (threshold >= 0) & (det > 0) &
                        (det * det > 4 * threshold * threshold * adj_f2) &
                        (adj_f2 > 1e-20 * trace2 * trace2);
  const Lanes inv = 1.0 / det;
  const Lanes z0 = (c00 * r0 + c01 * r1 + c02 * r2) * inv;
  const Lanes z1 = (c01 * r0 + c11 * r1 + c12 * r2) * inv;
  const Lanes z2 = (c02 * r0 + c12 * r1 + c22 * r2) * inv;
  Lanes out[n];
  for (int k = 0; k < n; ++k) out[k] = j[3 * k] * z0 + j[3 * k + 1] * z1 + j[3 * k + 2] * z2;
  std::memcpy(qi, out, sizeof out);
  std::memcpy(residual, &r0, sizeof r0);
  std::memcpy(residual + kLanes, &r1, sizeof r1);
  std::memcpy(residual + 2 * kLanes, &r2, sizeof r2);
  std::memcpy(sum_of_squares, &trace_jjt, sizeof trace_jjt);
  for (int u = 0; u < kLanes; ++u) {
    state[u] = cut[u] != 0 ? kAllCut : fast[u] != 0 ? kClosedForm : kEigenPath;
  }
}

// ---- prepared closed-form models, joints in lanes
// ------------------------------------------------
//
// A prepared kClosed3 model's record (Controller::prepare): the Jacobian's columns as 4-vectors
// (j[3k], j[3k + 1], j[3k + 2], 0), the form's columns (c0, c1, c2, 0), (c1, c3, c4, 0),
// (c2, c4, c5, 0) and (inv, inv, inv, inv), then the Jacobian's three rows as vectors of W doubles
// (row o: j[3k + o] in lane k, zeros beyond n). With them a model's command is a few vector
// operations, each lane doing what apply<N>() and solve_fixed() do for one residual row or one
// joint, in their order: the same bits.

// Four doubles: a row of the residual, or four joints of a row (GCC vector extensions: every
// operation acts on each lane as the scalar operation would).
using Quad = double __attribute__((vector_size(4 * sizeof(double))));

constexpr int record_lanes(int n) {
  return n <= 4 ? 4 : n <= 8 ? 8 : 16;
}
constexpr int record_stride(int lanes) {
  return 4 * lanes + 16 + 3 * lanes;
}

void write_record(const double* j, int n, const InverseForm& form, int lanes, double* record) {
  std::fill(record, record + record_stride(lanes), 0.0);
  for (int k = 0; k < n; ++k) {
    for (int o = 0; o < 3; ++o) record[4 * k + o] = j[3 * k + o];
  }
  double* c = record + 4 * lanes;
  const double* f = form.c;
  const double columns[3][3] = {{f[0], f[1], f[2]}, {f[1], f[3], f[4]}, {f[2], f[4], f[5]}};
  for (int col = 0; col < 3; ++col) {
    for (int o = 0; o < 3; ++o) c[4 * col + o] = columns[col][o];
  }
  for (int o = 0; o < 4; ++o) c[12 + o] = form.inv;
  double* rows = c + 16;
  for (int o = 0; o < 3; ++o) {
    for (int k = 0; k < n; ++k) rows[o * lanes + k] = j[3 * k + o];
  }
}

// Four doubles read at any address (aligned to 8 bytes; may alias the doubles), by reference:
// a returned vector would change the ABI between the kernel's variants.
using QuadAt = double __attribute__((vector_size(4 * sizeof(double)), aligned(8), may_alias));
inline const QuadAt& load(const double* p) {
  return *reinterpret_cast<const QuadAt*>(p);
}

// acc[k] += weight[m] * (q0[k] + (J_m^+ (xi - J_m q0))[k]) for the models m < count in order, from
// their records of W = 4 H lanes; acc and q0 hold W doubles (zeros beyond n).
template <int H>
inline __attribute__((always_inline)) void closed3_sum(const double* const* records,
                                                       const double* weights, int count, int n,
                                                       const double* xi, const double* q0,
                                                       double* acc) {
  constexpr int W = 4 * H;
  Quad q0_lanes[W];
  for (int k = 0; k < n; ++k) q0_lanes[k] = Quad{q0[k], q0[k], q0[k], q0[k]};
  const Quad x{xi[0], xi[1], xi[2], 0.0};
  Quad q0_row[H], sum[H];
  for (int h = 0; h < H; ++h) {
    q0_row[h] = load(q0 + 4 * h);
    sum[h] = load(acc + 4 * h);
  }
  for (int m = 0; m < count; ++m) {
    const double* record = records[m];
    Quad r = x;  // xi - J q0, one residual row per lane
    for (int k = 0; k < n; ++k) r -= load(record + 4 * k) * q0_lanes[k];
    const double* form = record + 4 * W;
    const Quad z = (load(form) * r[0] + load(form + 4) * r[1] + load(form + 8) * r[2]) *
                   load(form + 12);  // adj(J J^T) r / det
    const double* rows = form + 16;
    const double weight = weights[m];
    for (int h = 0; h < H; ++h) {
      // J^T z, one joint per lane
      const Quad qi = load(rows + 4 * h) * z[0] + load(rows + W + 4 * h) * z[1] +
                      load(rows + 2 * W + 4 * h) * z[2];
      sum[h] += weight * (q0_row[h] + qi);
    }
  }
  for (int h = 0; h < H; ++h) std::memcpy(acc + 4 * h, &sum[h], sizeof sum[h]);
}

XCSFARM_CLONES void closed3_sum4(const double* const* records, const double* weights, int count,
                                 int n, const double* xi, const double* q0, double* acc) {
  closed3_sum<1>(records, weights, count, n, xi, q0, acc);
}
XCSFARM_CLONES void closed3_sum8(const double* const* records, const double* weights, int count,
                                 int n, const double* xi, const double* q0, double* acc) {
  closed3_sum<2>(records, weights, count, n, xi, q0, acc);
}
XCSFARM_CLONES void closed3_sum16(const double* const* records, const double* weights, int count,
                                  int n, const double* xi, const double* q0, double* acc) {
  closed3_sum<4>(records, weights, count, n, xi, q0, acc);
}

}  // namespace

JointVector apply_pseudoinverse(const Jacobian& jacobian, const Eigen::Vector3d& v,
                                const PseudoinverseOptions& options) {
  JointVector out(jacobian.cols());
  apply_pseudoinverse<0>(jacobian.data(), static_cast<int>(jacobian.cols()), v, options,
                         out.data());
  return out;
}

SecondaryTask SecondaryTask::centre(const ArmModel& model, double gain) {
  SecondaryTask task;
  task.gain = gain;
  // A locked joint's target is its lock angle: no null-space drive on a joint that cannot move.
  task.target = model.has_locks() ? model.clamp(model.centre()) : model.centre();
  return task;
}

SecondaryTask& SecondaryTask::prefer(const ArmModel& model, const std::string& joint_name,
                                     double angle, const std::string& where) {
  const int i = model.active_index(joint_name);
  if (i < 0) throw InputError(where, "names no active joint of the arm: \"" + joint_name + "\"");
  if (!std::isfinite(angle)) throw InputError(where, "the preferred angle must be finite");
  target[i] = std::clamp(angle, model.lower()[i], model.upper()[i]);
  return *this;
}

Controller::Controller(const ArmModel& model, ControllerOptions options)
    : model_(model), options_(options) {}

double Controller::prepared_bytes_per_model(int dof) {
  return sizeof(InverseForm) + 2 * sizeof(int) + sizeof(unsigned char) +
         record_stride(record_lanes(dof)) * sizeof(double);
}

PreparedModels Controller::prepare(const ModelTable& table) const {
  XCSFARM_CHECK(table.task_dim() == 3 && table.dof() == model_.dof(),
                "model table has the wrong shape");
  const int n = table.dof();
  PreparedModels p;
  p.table_ = &table;
  p.options_ = options_.inverse;
  const auto count = static_cast<std::size_t>(table.size());
  p.forms_.resize(count);
  p.eigen_.assign(count, -1);
  p.finite_.assign(count, 0);
  p.record_.assign(count, -1);
  p.lanes_ = record_lanes(n);
  p.stride_ = record_stride(p.lanes_);
  int records = 0;
  for (int key = 0; key < table.size(); ++key) {
    const double* j = table.jacobian_data(key);
    const auto k = static_cast<std::size_t>(key);
    p.finite_[k] = Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>(j, 3, n).allFinite();
    if (!p.finite_[k]) continue;  // command() takes its per-step path, which zeroes such a model
    p.forms_[k] = analyse<0>(j, n, options_.inverse);
    if (p.forms_[k].path == InverseForm::kEigen) {
      const Jacobian copy = Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>(j, 3, n);
      p.eigen_[k] = static_cast<int>(p.inverses_.size());
      p.inverses_.push_back(pseudoinverse(copy, options_.inverse));
    }
    if (p.forms_[k].path == InverseForm::kClosed3) p.record_[k] = records++;
  }
  p.records_.resize(static_cast<std::size_t>(records) * static_cast<std::size_t>(p.stride_));
  for (int key = 0; key < table.size(); ++key) {
    const int r = p.record_[static_cast<std::size_t>(key)];
    if (r < 0) continue;
    write_record(table.jacobian_data(key), n, p.forms_[static_cast<std::size_t>(key)], p.lanes_,
                 p.records_.data() + static_cast<std::size_t>(r) * p.stride_);
  }
  return p;
}

JointVector Controller::solve(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                              const JointVector& q0, const JointVector& frozen,
                              const PreparedModels* prepared) const {
  switch (model_.dof()) {
    case 2:
      return solve_fixed<2>(models, xi_dot, q0, frozen, prepared);
    case 3:
      return solve_fixed<3>(models, xi_dot, q0, frozen, prepared);
    case 7:
      return solve_fixed<7>(models, xi_dot, q0, frozen, prepared);
    default:
      return solve_fixed<0>(models, xi_dot, q0, frozen, prepared);
  }
}

template <int N>
JointVector Controller::solve_fixed(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                                    const JointVector& q0, const JointVector& frozen,
                                    const PreparedModels* prepared) const {
  const int n = N > 0 ? N : model_.dof();
  double total = 0.0;
  bool weights_ok = true;
  for (int i = 0; i < models.size(); ++i) {
    const double a = models.activity(i);
    weights_ok = weights_ok && std::isfinite(a) && a > 0;
    total += a;
  }
  weights_ok = weights_ok && std::isfinite(total) && total > 0;
  const bool any_frozen = (frozen.array() != 0).any();

  const JointVector free_q0 = q0.cwiseProduct(JointVector::Ones(n) - frozen);
  JointVector out = JointVector::Zero(n);
  const auto weight_of = [&](int i) {
    return weights_ok ? models.activity(i) / total : 1.0 / models.size();
  };
  Jacobian copy(3, n);
  double qi[kMaxJoints];
  // Adds model i's weighted command to out.
  const auto add_model = [&](int i) {
    const double* j = models.jacobian(i).data();  // 3 x n, column-major
    if (any_frozen || !models.jacobian(i).allFinite()) {
      // Rare paths: a copy with the frozen joints' columns (or everything non-finite) zeroed.
      copy = models.jacobian(i);
      if (!copy.allFinite()) copy.setZero();
      for (int k = 0; k < n; ++k) {
        if (frozen[k] != 0) copy.col(k).setZero();
      }
      j = copy.data();
    }
    // J^+ xi_dot + (I - J^+ J) q0 = q0 + J^+ (xi_dot - J q0).
    Eigen::Vector3d residual = xi_dot;
    for (int k = 0; k < n; ++k) {
      residual[0] -= j[3 * k] * free_q0[k];
      residual[1] -= j[3 * k + 1] * free_q0[k];
      residual[2] -= j[3 * k + 2] * free_q0[k];
    }
    apply_pseudoinverse<N>(j, n, residual, options_.inverse, qi);
    const double weight = weight_of(i);
    for (int k = 0; k < n; ++k) out[k] += weight * (free_q0[k] + qi[k]);
  };
  // With the constants of the set's table: per model only what depends on the vector (no joint is
  // frozen: a frozen joint changes the Jacobian the constants were derived from).
  if (prepared != nullptr && prepared->table_ == models.table() && !any_frozen) {
    XCSFARM_CHECK(std::memcmp(&prepared->options_, &options_.inverse, sizeof options_.inverse) == 0,
                  "prepared models of a controller with other options");
    // Model i's command from its constants (its per-step path where it has none).
    const auto add_prepared = [&](int i) {
      const int key = models.key(i);
      const auto k = static_cast<std::size_t>(key);
      if (key < 0 || !prepared->finite_[k]) {
        add_model(i);
        return;
      }
      const double* j = models.jacobian_data(i);
      Eigen::Vector3d residual = xi_dot;
      for (int c = 0; c < n; ++c) {
        residual[0] -= j[3 * c] * free_q0[c];
        residual[1] -= j[3 * c + 1] * free_q0[c];
        residual[2] -= j[3 * c + 2] * free_q0[c];
      }
      const int e = prepared->eigen_[k];
      apply<N>(prepared->forms_[k], j, n, residual, options_.inverse,
               e >= 0 ? &prepared->inverses_[static_cast<std::size_t>(e)] : nullptr, qi);
      const double weight = weight_of(i);
      for (int c = 0; c < n; ++c) out[c] += weight * (free_q0[c] + qi[c]);
    };
    // Runs of consecutive closed-form models through the kernel, the others model by model, all
    // summed in order.
    alignas(64) double acc[kMaxJoints], q0_lanes[kMaxJoints];
    std::fill(q0_lanes, q0_lanes + kMaxJoints, 0.0);
    std::copy(free_q0.data(), free_q0.data() + n, q0_lanes);
    constexpr int kRun = 64;
    const double* run_records[kRun];
    double run_weights[kRun];
    const auto closed3_run = [&](int count) {
      std::fill(acc, acc + kMaxJoints, 0.0);
      std::copy(out.data(), out.data() + n, acc);
      const auto sum = prepared->lanes_ == 4   ? closed3_sum4
                       : prepared->lanes_ == 8 ? closed3_sum8
                                               : closed3_sum16;
      sum(run_records, run_weights, count, n, xi_dot.data(), q0_lanes, acc);
      std::copy(acc, acc + n, out.data());
    };
    int count = 0;
    for (int i = 0; i < models.size(); ++i) {
      const int key = models.key(i);
      const int record = key >= 0 ? prepared->record_[static_cast<std::size_t>(key)] : -1;
      if (record < 0) {
        if (count > 0) closed3_run(count);
        count = 0;
        add_prepared(i);
        continue;
      }
      run_records[count] =
          prepared->records_.data() + static_cast<std::size_t>(record) * prepared->stride_;
      run_weights[count] = weight_of(i);
      if (++count == kRun) {
        closed3_run(count);
        count = 0;
      }
    }
    if (count > 0) closed3_run(count);
    return out;
  }
  int first = 0;  // the models before it are summed into out
  if constexpr (N == 7) {
    if (!any_frozen) first = solve_lanes7(models, xi_dot, free_q0, weight_of, add_model, out);
  }
  for (int i = first; i < models.size(); ++i) add_model(i);
  return out;
}

// The loop of solve_fixed<7>() over whole groups of eight finite models, through pinv_lanes7():
// the same sums in the same order (bit for bit). Returns the index of the first model it left to
// the caller: the rest after the last whole group, or from the first group holding a non-finite
// Jacobian on.
template <typename WeightOf, typename AddModel>
int Controller::solve_lanes7(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                             const JointVector& free_q0, WeightOf&& weight_of, AddModel&& add_model,
                             JointVector& out) const {
  constexpr int n = 7;
  constexpr int kEntries = 3 * n;
  const PseudoinverseOptions& o = options_.inverse;
  const double abs2 = o.absolute_cutoff * o.absolute_cutoff;
  const double rel2 = o.relative_cutoff * o.relative_cutoff;
  const double mu2 = o.damping * o.damping;
  alignas(64) double jt[kEntries * kLanes];
  alignas(64) double residual[3 * kLanes];
  alignas(64) double qi[n * kLanes];
  alignas(64) double sum_of_squares[kLanes];
  int state[kLanes];
  int i0 = 0;
  for (; i0 + kLanes <= models.size(); i0 += kLanes) {
    for (int u = 0; u < kLanes; ++u) {
      const double* j = models.jacobian_data(i0 + u);
      for (int e = 0; e < kEntries; ++e) jt[e * kLanes + u] = j[e];
    }
    pinv_lanes7(jt, xi_dot.data(), free_q0.data(), abs2, rel2, mu2, o.damping > 0, residual, qi,
                sum_of_squares, state);
    // An infinite or NaN entry makes the sum of squares non-finite (so may an overflow): such a
    // group takes the scalar path, which zeroes non-finite models.
    bool finite = true;
    for (int u = 0; u < kLanes; ++u) finite = finite && std::isfinite(sum_of_squares[u]);
    if (!finite) {
      for (int u = 0; u < kLanes; ++u) add_model(i0 + u);
      continue;
    }
    for (int u = 0; u < kLanes; ++u) {
      double q[n];
      if (state[u] == kClosedForm) {
        for (int k = 0; k < n; ++k) q[k] = qi[k * kLanes + u];
      } else if (state[u] == kAllCut) {
        for (int k = 0; k < n; ++k) q[k] = 0.0;
      } else {
        const Eigen::Vector3d r(residual[u], residual[kLanes + u], residual[2 * kLanes + u]);
        const Jacobian jacobian = models.jacobian(i0 + u);
        Eigen::Map<Eigen::VectorXd>(q, n) = pseudoinverse(jacobian, o) * r;
      }
      const double weight = weight_of(i0 + u);
      for (int k = 0; k < n; ++k) out[k] += weight * (free_q0[k] + q[k]);
    }
  }
  return i0;
}

JointVector Controller::command(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                                const JointVector& q, const SecondaryTask& task,
                                const PreparedModels* prepared) const {
  const int n = model_.dof();
  XCSFARM_CHECK(q.size() == n && task.target.size() == n, "posture or task has the wrong size");
  if (models.empty()) return JointVector::Zero(n);
  XCSFARM_CHECK(models.task_dim() == 3 && models.dof() == n, "local models have the wrong shape");
  const Eigen::Vector3d goal = xi_dot.allFinite() ? xi_dot : Eigen::Vector3d::Zero();
  const JointVector posture = model_.clamp(q);
  const JointVector q0 = task.velocity(posture);
  JointVector frozen = JointVector::Zero(n);
  JointVector out = solve(models, goal, q0, frozen, prepared);
  if (!options_.limit_aware) return out;
  // Freeze joints pushed into a limit they sit at, until no further joint is; at most n passes.
  for (int pass = 0; pass < n; ++pass) {
    bool changed = false;
    for (int k = 0; k < n; ++k) {
      const bool at_lower = posture[k] <= model_.lower()[k] && out[k] < 0;
      const bool at_upper = posture[k] >= model_.upper()[k] && out[k] > 0;
      if (frozen[k] == 0 && (at_lower || at_upper)) {
        frozen[k] = 1;
        changed = true;
      }
    }
    if (!changed) break;
    out = solve(models, goal, q0, frozen, prepared);
    for (int k = 0; k < n; ++k) {
      if (frozen[k] != 0) out[k] = 0.0;
    }
  }
  return out;
}

}  // namespace xcsfarm::arm
