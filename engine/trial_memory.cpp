#include "engine/trial_memory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "arm/arm_model.hpp"
#include "engine/evaluation.hpp"
#include "engine/learner.hpp"
#include "engine/records.hpp"

namespace xcsfarm::engine {

TrialMemory estimate_trial_memory(const TrialConfig& c) {
  const arm::ArmModel model(c.arm);
  TrialMemory m;
  m.curve_points = static_cast<double>(c.iterations / c.record_interval);
  m.test_points = static_cast<double>(c.iterations / c.test.interval);
  // The denser tests after body changes, at most one per after_event_interval of each span.
  if (c.test.after_event_interval > 0) {
    for (const BodyEvent& e : c.events) {
      const double span = static_cast<double>(
          std::min(c.test.after_event_span, std::max<std::int64_t>(0, c.iterations - e.at)));
      m.test_points += std::floor(span / static_cast<double>(c.test.after_event_interval)) + 1;
    }
  }
  m.fields = static_cast<double>(c.xcsf.max_population);
  m.tasks = static_cast<double>(c.test.tasks);
  m.movement_steps = c.movement.enabled ? static_cast<double>(c.movement.steps) : 0.0;

  const double points = m.curve_points * static_cast<double>(sizeof(CurvePoint)) +
                        m.test_points * static_cast<double>(sizeof(TestPoint));
  // The trial's own vectors, their copy in the records (or the checkpoint's writer), and the
  // checkpoint image or the trial file's columns and bytes.
  m.records = 3 * points;
  const double fields = receptive_field_bytes(model, c);
  // The learner, and its receptive fields recorded while it is held.
  m.learner = learner_storage_bytes(model, c) + fields;
  // One task set per body (each event's body re-aims the same tasks).
  m.test_tasks = m.tasks * static_cast<double>(sizeof(ReachingTask)) *
                 static_cast<double>(c.events.size() + 1);
  // q (dof), the end effector in both task spaces (3 + 3) and the distance per step, and the
  // same again as the trial file's columns and as its bytes, read back to seal it.
  const double per_step = (model.dof() + 7) * static_cast<double>(sizeof(double));
  m.movement = 3 * m.movement_steps * per_step;
  // Read back from the trial file: the points, the receptive fields and the movement.
  m.kept = points + fields + m.movement / 3;
  return m;
}

std::string format_bytes(double bytes) {
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int unit = 0;
  while (bytes >= 1024 && unit < 6) {
    bytes /= 1024;
    ++unit;
  }
  char text[64];
  if (unit == 0 || bytes >= 100 || bytes == std::floor(bytes)) {
    std::snprintf(text, sizeof text, "%.0f %s", bytes, units[unit]);
  } else {
    std::snprintf(text, sizeof text, "%.1f %s", bytes, units[unit]);
  }
  return text;
}

namespace {

std::string count(double value, const char* one, const char* many) {
  char text[64];
  std::snprintf(text, sizeof text, "%.0f %s", value, value == 1 ? one : many);
  return text;
}

}  // namespace

std::string describe_memory(const TrialMemory& m) {
  std::string out = "about " + format_bytes(m.total()) + " for " +
                    count(m.curve_points, "curve point", "curve points") + ", " +
                    count(m.test_points, "test point", "test points") + ", " +
                    count(m.fields, "receptive field", "receptive fields") + ", " +
                    count(m.tasks, "test task", "test tasks");
  if (m.movement_steps > 0)
    out += ", " + count(m.movement_steps, "movement step", "movement steps");
  return out;
}

const char* largest_memory_key(const TrialMemory& m) {
  const char* key = "iterations";
  double largest = m.records;
  const auto consider = [&](double part, const char* part_key) {
    if (part > largest) {
      largest = part;
      key = part_key;
    }
  };
  consider(m.learner, "xcsf/max_population");
  consider(m.test_tasks, "test/tasks");
  consider(m.movement, "movement/steps");
  return key;
}

}  // namespace xcsfarm::engine
