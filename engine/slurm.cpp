#include "engine/slurm.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/results.hpp"
#include "engine/study.hpp"
#include "engine/trial_file.hpp"
#include "engine/version.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

// Characters that #SBATCH lines (where '#' starts a comment) or Slurm's output-file patterns (%j,
// %a, ...) would misread.
std::optional<char> unsafe_path_char(const std::string& path) {
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f || c == ' ' || c == '%' || c == '#' || c == '"' || c == '\'' ||
        c == '\\') {
      return c;
    }
  }
  return std::nullopt;
}

std::string describe(char c) {
  if (c == ' ') return "a space";
  if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "a control character";
  std::string quoted(3, '\'');
  quoted[1] = c;
  return quoted;
}

// (std::regex would do, but GCC 12's <regex> trips -Wmaybe-uninitialized under the sanitizers.)
bool all_digits(const std::string& s) {
  return !s.empty() && s.size() <= 9 && s.find_first_not_of("0123456789") == std::string::npos;
}

// Slurm's time formats: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S; or UNLIMITED / INFINITE.
bool slurm_time(const std::string& t) {
  if (t == "UNLIMITED" || t == "INFINITE") return true;
  std::string rest = t;
  if (const auto dash = rest.find('-'); dash != std::string::npos) {
    if (!all_digits(rest.substr(0, dash))) return false;
    rest = rest.substr(dash + 1);
  }
  int parts = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t colon = rest.find(':', start);
    if (!all_digits(rest.substr(start, colon == std::string::npos ? colon : colon - start))) {
      return false;
    }
    ++parts;
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return parts <= 3;
}

bool slurm_memory(const std::string& m) {
  const bool unit = !m.empty() && std::string("KMGT").find(m.back()) != std::string::npos;
  return all_digits(unit ? m.substr(0, m.size() - 1) : m);
}

bool partition_list(const std::string& p) {
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = p.find(',', start);
    const std::string name = p.substr(start, comma == std::string::npos ? comma : comma - start);
    if (name.empty()) return false;
    for (const char c : name) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '.' && c != '-') {
        return false;
      }
    }
    if (comma == std::string::npos) return true;
    start = comma + 1;
  }
}

void check_options(const SlurmOptions& o, const std::string& study_dir) {
  std::vector<InputProblem> problems;
  if (o.trials_per_task < 1) problems.push_back({"--trials-per-task", "must be at least 1"});
  if (o.throttle < 0) problems.push_back({"--throttle", "must be at least 0 (0: no limit)"});
  if (o.cpus_per_task < 1 || o.cpus_per_task > kMaxJobs) {
    problems.push_back({"--cpus-per-task", "must be in [1, " + std::to_string(kMaxJobs) +
                                               "] (each task's --jobs; got " +
                                               std::to_string(o.cpus_per_task) + ")"});
  }
  if (!o.time.empty() && !slurm_time(o.time)) {
    problems.push_back({"--time", "\"" + o.time +
                                      "\" is not a Slurm time limit (MM, HH:MM:SS, D-HH, "
                                      "D-HH:MM:SS, ...)"});
  }
  if (!o.mem.empty() && !slurm_memory(o.mem)) {
    problems.push_back(
        {"--mem", "\"" + o.mem + "\" is not a Slurm memory size (a number with K, M, G or T)"});
  }
  if (!o.partition.empty() && !partition_list(o.partition)) {
    problems.push_back({"--partition", "\"" + o.partition +
                                           "\" is not a partition name (letters, digits, "
                                           "'_', '.', '-'; a comma between several)"});
  }
  if (const auto c = unsafe_path_char(study_dir)) {
    problems.push_back({"--out", "the study directory " + study_dir + " contains " + describe(*c) +
                                     ", which #SBATCH lines and Slurm's log-file patterns "
                                     "misread: choose a path without it"});
  }
  if (o.manifest_path.empty()) problems.push_back({"manifest", "no manifest path given"});
  if (o.executable.empty()) problems.push_back({"executable", "no xcsf-arm path given"});
  if (!problems.empty()) throw InputError(std::move(problems));
}

int next_generation(const fs::path& slurm_dir) {
  int last = 0;
  std::error_code ec;
  if (!fs::is_directory(slurm_dir, ec)) return 1;
  const std::string prefix = "array-", suffix = ".sbatch";
  for (const auto& entry : fs::directory_iterator(slurm_dir, ec)) {
    const std::string file = entry.path().filename().string();
    if (file.size() <= prefix.size() + suffix.size() || file.rfind(prefix, 0) != 0 ||
        file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    const std::string number =
        file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
    if (all_digits(number)) last = std::max(last, std::stoi(number));
  }
  return last + 1;
}

// #SBATCH lines common to both scripts.
std::string resource_lines(const SlurmOptions& o) {
  std::ostringstream s;
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) s << "#SBATCH --time=" << o.time << "\n";
  return s.str();
}

}  // namespace

std::string shell_quote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

std::string format_trial_list(const std::vector<int>& sorted_trials) {
  std::string out;
  for (std::size_t i = 0; i < sorted_trials.size();) {
    std::size_t j = i;
    while (j + 1 < sorted_trials.size() && sorted_trials[j + 1] == sorted_trials[j] + 1) ++j;
    if (!out.empty()) out += ",";
    out += std::to_string(sorted_trials[i]);
    if (j > i) {
      out += '-';
      out += std::to_string(sorted_trials[j]);
    }
    i = j + 1;
  }
  return out;
}

SlurmPlan plan_slurm(const Manifest& manifest, const SlurmOptions& options) {
  const std::string dir =
      options.out_dir.empty() ? (fs::path("results") / manifest.study).string() : options.out_dir;
  SlurmPlan plan;
  plan.study_dir = fs::absolute(dir).lexically_normal().string();
  if (plan.study_dir.size() > 1 && plan.study_dir.back() == '/') plan.study_dir.pop_back();
  check_options(options, plan.study_dir);

  // Created or checked as a run would (nothing of another manifest is overwritten); the trials
  // that live runs claim are read under the same lock.
  std::map<TrialKey, LockHolder> claimed;
  {
    FileLock study_lock = claim_study(manifest, plan.study_dir, false);
    claimed = live_claims(plan.study_dir, true);
  }

  for (const Experiment& e : manifest.experiments) {
    std::vector<int> todo;
    for (int t = 0; t < manifest.trials; ++t) {
      ++plan.total;
      const std::string result = trial_path(plan.study_dir, e.name, t, ".h5");
      if (fs::exists(result)) {
        try {
          read_trial_file(result, manifest, e, t);
          ++plan.done;
          continue;
        } catch (const std::exception& error) {
          // The array task's run sets it aside and runs the trial again.
          plan.warnings.push_back("warning: " + trial_name(e.name, t) + ": " + error.what() +
                                  "; the trial runs again");
        }
      } else if (claimed.count({e.name, t}) != 0 ||
                 FileLock::holder(trial_path(plan.study_dir, e.name, t, ".lock"))) {
        plan.running.push_back(trial_name(e.name, t));
        continue;
      }
      todo.push_back(t);
    }
    for (std::size_t i = 0; i < todo.size(); i += options.trials_per_task) {
      const std::size_t end = std::min(todo.size(), i + options.trials_per_task);
      plan.tasks.push_back({e.name, std::vector<int>(todo.begin() + i, todo.begin() + end)});
    }
  }
  return plan;
}

void write_slurm_scripts(SlurmPlan& plan, const Manifest& manifest, const SlurmOptions& options) {
  if (plan.tasks.empty()) throw std::logic_error("write_slurm_scripts: nothing to do");
  const fs::path slurm_dir = fs::path(plan.study_dir) / "slurm";
  plan.generation = next_generation(slurm_dir);
  const std::string g = std::to_string(plan.generation);
  const std::string logs = (slurm_dir / "logs").string();
  std::error_code ec;
  fs::create_directories(logs, ec);
  if (ec) throw std::runtime_error("cannot create " + logs + ": " + ec.message());
  const std::string exe = shell_quote(fs::absolute(options.executable).string());
  const std::string manifest_path = shell_quote(fs::absolute(options.manifest_path).string());
  const std::string study = shell_quote(plan.study_dir);
  plan.array_script = (slurm_dir / ("array-" + g + ".sbatch")).string();
  plan.merge_script = (slurm_dir / ("merge-" + g + ".sbatch")).string();

  int trials = 0;
  for (const SlurmTask& t : plan.tasks) trials += static_cast<int>(t.trials.size());
  std::ostringstream a;
  a << "#!/bin/bash\n"
    << "# Study " << manifest.study << ", submission " << g << ": " << trials << " trial(s) in "
    << plan.tasks.size() << " array task(s), written by xcsf-arm slurm (engine " << version_string()
    << ").\n"
    << "# Submit: sbatch --parsable " << plan.array_script << "\n"
    << "#   then: sbatch --dependency=afterany:<its job id> " << plan.merge_script << "\n"
    << "#SBATCH --job-name=xcsf-arm-" << manifest.study << "\n"
    << "#SBATCH --array=0-" << plan.tasks.size() - 1;
  if (options.throttle > 0) a << "%" << options.throttle;
  a << "\n"
    << "#SBATCH --cpus-per-task=" << options.cpus_per_task << "\n"
    << "#SBATCH --ntasks=1\n";
  if (!options.mem.empty()) a << "#SBATCH --mem=" << options.mem << "\n";
  a << resource_lines(options) << "#SBATCH --output=" << logs << "/array-" << g << "_%A_%a.out\n"
    << "set -euo pipefail\n"
    << "# One line per array task: the experiment and its trials.\n"
    << "tasks=(\n";
  for (const SlurmTask& t : plan.tasks) {
    a << "  '" << t.experiment << " " << format_trial_list(t.trials) << "'\n";
  }
  a << ")\n"
    << "read -r experiment trials <<<\"${tasks[$SLURM_ARRAY_TASK_ID]}\"\n"
    << "# On SIGTERM (scancel, or the time limit) the run checkpoints its trials and exits 143;\n"
    << "# running xcsf-arm slurm again submits them, and they resume from the checkpoints.\n"
    << "exec " << exe << " run " << manifest_path << " --out " << study
    << " --experiments \"$experiment\" --trials \"$trials\" --jobs \"$SLURM_CPUS_PER_TASK\" "
       "--skip-running\n";
  write_file_atomically(plan.array_script, a.str());

  std::ostringstream m;
  m << "#!/bin/bash\n"
    << "# Study " << manifest.study << ", submission " << g
    << ": writes results.h5 once the array is over (however its tasks ended).\n"
    << "#SBATCH --job-name=xcsf-arm-merge-" << manifest.study << "\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --ntasks=1\n"
    << resource_lines(options) << "#SBATCH --output=" << logs << "/merge-" << g << "_%j.out\n"
    << "set -euo pipefail\n"
    << exe << " merge " << study << "\n"
    << "exec " << exe << " status " << study << "\n";
  write_file_atomically(plan.merge_script, m.str());
  for (const std::string& path : {plan.array_script, plan.merge_script}) {
    fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add, ec);
  }
}

}  // namespace xcsfarm::engine
