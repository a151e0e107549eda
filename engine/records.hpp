#pragma once
// What a trial records (docs/RESULTS.md): its test points, its learning curve, its final
// receptive fields and the single movement. The per-point records are described field by field
// once, below (RecordColumns<T>), and the trial file, results.h5's series, checkpoints, CSV export
// and the `trial` command's JSON are written from that description.

#include <Eigen/Core>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/receptive_fields.hpp"

namespace xcsfarm::engine {

using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One offline test (engine/evaluation.hpp).
struct TestResult {
  int tasks = 0;
  int reached = 0;
  double reach_share = 0.0;          // reached / tasks
  double path_efficiency = 0.0;      // mean over reached tasks (0 when none was reached)
  double path_efficiency_all = 0.0;  // mean over all tasks, unreached counting 0
  double mean_steps = 0.0;           // steps to success, mean over reached tasks
};

struct TestPoint {
  std::int64_t iteration = 0;
  TestResult result;
};

// One learning-curve point: the state after `iteration` iterations and the means over the
// record_interval iterations before it.
struct CurvePoint {
  std::int64_t iteration = 0;
  int macro = 0;
  std::int64_t micro = 0;
  double mean_error = 0.0;      // mean absolute prediction error (task units per step)
  double learning_share = 0.0;  // share of iterations that triggered learning
};

struct MovementTrace {
  Rows q;                        // steps x dof, rad
  Rows cartesian;                // steps x 3, m
  Rows egocentric;               // steps x 3
  std::vector<double> distance;  // Cartesian distance to the goal, m
  int switch_at = 0;
  int reached_at = -1;  // first step within the success distance, -1 when never
};

struct TrialRecords {
  std::vector<TestPoint> tests;
  std::vector<CurvePoint> curve;
  // The final receptive fields with their extents (an `extents` column, K x n: paper Fig. 8), in
  // name order; empty for a learner without fields.
  ReceptiveFields population;
  MovementTrace movement;  // empty unless movement.enabled
  double seconds = 0.0;
};

// One column of a per-point record: its name in files and the JSON output, and what it holds.
struct RecordColumn {
  const char* name;
  const char* doc;
};

// Specialised for TestPoint and CurvePoint: visit(member, RecordColumn) for every column, in the
// order of files and checkpoints. Integer columns are the int and std::int64_t members.
template <typename T>
struct RecordColumns;

template <>
struct RecordColumns<TestPoint> {
  template <typename Self, typename Visit>
  static void fields(Self& p, Visit&& visit) {
    visit(p.iteration, RecordColumn{"iteration", "learning iterations before the test"});
    visit(p.result.tasks, RecordColumn{"tasks", "reaching tasks of the test"});
    visit(p.result.reached, RecordColumn{"reached", "tasks reached"});
    visit(p.result.reach_share, RecordColumn{"reach", "share of the tasks reached"});
    visit(p.result.path_efficiency,
          RecordColumn{"path_efficiency", "mean path efficiency of the reached tasks"});
    visit(p.result.path_efficiency_all,
          RecordColumn{"path_efficiency_all", "mean path efficiency, unreached tasks counting 0"});
    visit(p.result.mean_steps, RecordColumn{"mean_steps", "mean steps to reach, reached tasks"});
  }
};

template <>
struct RecordColumns<CurvePoint> {
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    visit(c.iteration, RecordColumn{"iteration", "learning iterations so far"});
    visit(c.macro, RecordColumn{"macro", "receptive fields (macro-classifiers)"});
    visit(c.micro, RecordColumn{"micro", "numerosity sum (micro-classifiers)"});
    visit(c.mean_error,
          RecordColumn{"mean_error", "mean absolute prediction error over the interval"});
    visit(c.learning_share,
          RecordColumn{"learning_share", "share of the interval's iterations that learnt"});
  }
};

// Calls visit(member, column) for every column of `record` (const or not; a temporary to visit
// the columns alone).
template <typename Self, typename Visit>
void for_each_column(Self&& record, Visit&& visit) {
  RecordColumns<std::remove_cvref_t<Self>>::fields(record, visit);
}

}  // namespace xcsfarm::engine
