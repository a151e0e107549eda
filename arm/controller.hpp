#pragma once
// Inverse velocity kinematics over a set of local linear models (paper eqs. 4 and 5):
//
//   q_dot_i = J_i^+ xi_dot + (I - J_i^+ J_i) q_dot_0      for every model i
//   q_dot   = sum_i a_i q_dot_i / sum_i a_i               (eq. 5, activity-weighted average)
//
// With one model of weight 1 this is plain pseudoinverse control with null-space redundancy
// resolution. The pseudoinverse is defined by the eigen-decomposition of J J^T (3 x 3), which
// gives J's singular values sigma_k = sqrt(lambda_k) and left singular vectors: J^+ = J^T U W U^T.
// Truncated (default): W_kk = 1 / lambda_k for sigma_k > max(absolute_cutoff, relative_cutoff *
// sigma_max), else 0 -- a zero Jacobian (an untrained model) gives J^+ = 0 and the command q_dot_0.
// Damped least squares (damping mu > 0): W_kk = 1 / (lambda_k + mu^2), i.e. J^T (J J^T + mu^2
// I)^-1. Either way the command is finite and, per model, bounded by |xi_dot| / cutoff + 2
// |q_dot_0|. The controller never forms J^+: per model it applies it to one vector
// (apply_pseudoinverse), in closed form wherever no singular value is cut, which is nearly always
// (the inversion is a large share of a control step). Nothing here allocates on the heap.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "arm/arm_model.hpp"
#include "core/fields.hpp"
#include "core/local_models.hpp"

namespace xcsfarm::arm {

// dof x 3: a pseudoinverse of a Jacobian.
using JacobianInverse = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::ColMajor, kMaxJoints, 3>;

struct PseudoinverseOptions {
  // Singular values at or below relative_cutoff * sigma_max are treated as zero (truncated SVD).
  double relative_cutoff = 1e-3;
  // Singular values at or below this (task units per rad) are always zero; a Jacobian whose largest
  // singular value is below it inverts to zero.
  double absolute_cutoff = 1e-9;
  // Damped least squares factor mu (task units per rad); 0 selects truncation.
  double damping = 0.0;
};

struct ControllerOptions {
  PseudoinverseOptions inverse;
  // Joint-limit awareness (an extension; the paper's controller has none, so it is off by default):
  // a joint that sits at a limit and is commanded further into it is taken out of the inversion
  // (its Jacobian column and its q_dot_0 entry are zeroed) and the command is solved again, so the
  // remaining joints do the task. Without it the greedy controller can stall a few millimetres from
  // a goal when clamping cancels the task motion (see docs and tests/arm/controller_test.cpp).
  bool limit_aware = false;
};

// The pseudoinverse of `jacobian` (3 x dof) as described in the file comment.
JacobianInverse pseudoinverse(const Jacobian& jacobian, const PseudoinverseOptions& options);

// pseudoinverse(jacobian, options) * v without forming the matrix: where no singular value is cut,
// in closed form, J^T (J J^T + mu^2 I)^-1 v through the 3 x 3 adjugate (a few dozen multiply-adds;
// what the controller does per local model); otherwise through pseudoinverse(). Equal to it up to
// rounding (relative 1e-10 for the conditioning the closed form accepts).
JointVector apply_pseudoinverse(const Jacobian& jacobian, const Eigen::Vector3d& v,
                                const PseudoinverseOptions& options);

// What applying J^+ to a vector needs of J alone (and the pseudoinverse options): which path
// applies and the closed form's matrix. The controller splits each model's J^+ v into analysing J
// and applying the result to v, so that it may analyse a constant model once for many vectors
// (Controller::prepare) with the same operations in the same order as at every step.
struct InverseForm {
  enum Path : int {
    kAllCut,   // every singular value is cut: J^+ v = 0
    kClosed2,  // two joints: c = (b00, b11, b01) of J^T J (+ mu^2 I), inv = 1 / det
    kClosed3,  // c = (c00, c01, c02, c11, c12, c22) of adj(J J^T (+ mu^2 I)), inv = 1 / det
    kEigen,    // near-singular or rank-deficient: the eigen-decomposition's J^+
  };
  int path = kAllCut;
  double c[6] = {};
  double inv = 0.0;
};

// The controller's constants of a ModelTable (core/local_models.hpp), made by
// Controller::prepare(): per model its InverseForm, the pseudoinverse where that is the eigen
// path's, and whether it is finite. A command given them computes the bits it computes without.
class PreparedModels {
 public:
  const ModelTable& table() const { return *table_; }
  // Model `key`'s analysis (its path: how often the eigen path is taken, for tests and reports).
  const InverseForm& form(int key) const { return forms_[static_cast<std::size_t>(key)]; }

 private:
  friend class Controller;
  const ModelTable* table_ = nullptr;
  PseudoinverseOptions options_;    // what they were made for
  std::vector<InverseForm> forms_;  // per key
  std::vector<int> eigen_;          // per key: index into inverses_, or -1
  std::vector<JacobianInverse> inverses_;
  std::vector<unsigned char> finite_;  // per key: every entry of the Jacobian is finite
  // Per closed-form (kClosed3) key its record in records_ (else -1): the Jacobian's columns and
  // the form as 4-vectors and the Jacobian's rows as vectors of `lanes_` doubles, the layout of
  // the kernel that applies them (arm/controller.cpp).
  std::vector<int> record_;
  std::vector<double> records_;
  int lanes_ = 0;
  int stride_ = 0;  // doubles per record
};

// The secondary task q_dot_0 = gain (target - q) (paper section 2.1): target is the centre of each
// joint's range, except for joints given a preferred angle (paper section 4.4). Switch tasks during
// a movement by passing a different one to Controller::command().
struct SecondaryTask {
  double gain = 0.1;   // s, 0 < s <= 1 in the paper; 0 disables null-space motion
  JointVector target;  // rad, dof entries

  // The centre constraint for `model`.
  static SecondaryTask centre(const ArmModel& model, double gain = 0.1);
  // This task with joint `joint_name` preferring `angle` (clamped to its limits). Throws
  // InputError naming `where` when the joint is unknown or inactive.
  SecondaryTask& prefer(const ArmModel& model, const std::string& joint_name, double angle,
                        const std::string& where = "joint");

  // q_dot_0 at posture q.
  JointVector velocity(const JointVector& q) const { return gain * (target - q); }
};

class Controller {
 public:
  explicit Controller(const ArmModel& model, ControllerOptions options = {});

  // The joint velocity (dof entries, rad per step, before velocity limiting) that moves the end
  // effector by `xi_dot` according to `models`, resolving redundancy with `task` at posture `q`.
  // An empty set (nothing learnt yet) gives zero. Non-positive or non-finite activities are
  // replaced by equal weights. `models` must be 3 x dof. With `prepared` (prepare() of
  // models.table()), the constant models' analysis is taken from it: the same command, bit for
  // bit, in less time.
  JointVector command(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                      const JointVector& q, const SecondaryTask& task,
                      const PreparedModels* prepared = nullptr) const;

  // What command() derives from the Jacobians of `table` alone, for many commands over its models
  // (a test of a frozen learner). The table must outlive the result.
  PreparedModels prepare(const ModelTable& table) const;
  // The bytes prepare() holds per model of an arm with `dof` joints (not counting the rare eigen
  // path's J^+): the memory estimate's share.
  static double prepared_bytes_per_model(int dof);

  const ControllerOptions& options() const { return options_; }

 private:
  // One pass of eqs. 4 and 5 with the joints in `frozen` (1 = frozen) taken out.
  JointVector solve(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                    const JointVector& q0, const JointVector& frozen,
                    const PreparedModels* prepared) const;
  template <int N>  // N joints fixed at compile time (0: any)
  JointVector solve_fixed(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                          const JointVector& q0, const JointVector& frozen,
                          const PreparedModels* prepared) const;
  template <typename WeightOf, typename AddModel>
  int solve_lanes7(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                   const JointVector& free_q0, WeightOf&& weight_of, AddModel&& add_model,
                   JointVector& out) const;

  const ArmModel& model_;
  ControllerOptions options_;
};

}  // namespace xcsfarm::arm

template <>
struct xcsfarm::Described<xcsfarm::arm::ControllerOptions> {
  static constexpr const char* kName = "controller";
  static constexpr const char* kDoc =
      "The controller's pseudoinverse (paper eqs. 4 and 5; arm/controller.hpp).";
  template <typename Self, typename Visit>
  static void fields(Self& o, Visit&& visit) {
    visit(o.inverse.relative_cutoff,
          Field("relative_cutoff", FieldGroup::kProtocol,
                "singular values at or below relative_cutoff x sigma_max count as zero "
                "(truncated SVD)")
              .in_left_open(0, 1));
    visit(o.inverse.absolute_cutoff, Field("absolute_cutoff", FieldGroup::kProtocol,
                                           "singular values at or below this always count as zero")
                                         .unit("task units per rad")
                                         .at_least(0));
    visit(o.inverse.damping, Field("damping", FieldGroup::kProtocol,
                                   "damped least squares factor mu; 0 selects truncation")
                                 .unit("task units per rad")
                                 .at_least(0));
    visit(o.limit_aware,
          Field("limit_aware", FieldGroup::kExperimental,
                "joint-limit awareness, an extension the paper's controller lacks: a joint at a "
                "limit that is commanded further is taken out of the inversion"));
  }
};
