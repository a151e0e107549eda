// xcsf-arm schema | options: what the engine's option descriptions give users, the study
// manifest's JSON Schema and the options reference (engine/reference.hpp).

#include <iostream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/fields.hpp"
#include "engine/reference.hpp"

namespace xcsfarm::cli {
namespace {

struct OptionsFlags {
  bool json = false;
  std::string group;
};

int run_options(const OptionsFlags& f) {
  if (!f.group.empty()) {
    bool known = false;
    for (const FieldGroup g : {FieldGroup::kPaper, FieldGroup::kProtocol, FieldGroup::kEngine,
                               FieldGroup::kExperimental}) {
      known = known || f.group == group_name(g);
    }
    if (!known) {
      throw InputError("--group", "must be one of paper, protocol, engine, experimental (got \"" +
                                      f.group + "\")");
    }
  }
  if (!f.json && f.group.empty()) {
    std::cout << engine::options_reference();
    return kExitOk;
  }
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : engine::options_reference_json()) {
    if (f.group.empty() || row["group"] == f.group) rows.push_back(row);
  }
  if (f.json) {
    std::cout << rows.dump(2) << "\n";
    return kExitOk;
  }
  for (const auto& row : rows) {
    std::cout << row["document"].get<std::string>() << " " << row["pointer"].get<std::string>()
              << " (" << row["type"].get<std::string>() << ", default "
              << row["default"].get<std::string>() << "): " << row["doc"].get<std::string>()
              << "\n";
  }
  return kExitOk;
}

}  // namespace

void add_reference_commands(CLI::App& app, std::function<int()>& action) {
  CLI::App* schema = app.add_subcommand(
      "schema", "Print the study manifest's JSON Schema (configs/manifest.schema.json)");
  schema->callback([&action] {
    action = [] {
      std::cout << engine::manifest_schema().dump(2) << "\n";
      return kExitOk;
    };
  });

  auto f = std::make_shared<OptionsFlags>();
  CLI::App* options = app.add_subcommand(
      "options", "Print every option with its default, range, unit and meaning (docs/OPTIONS.md)");
  options->add_flag("--json", f->json, "One JSON object per option instead of Markdown");
  options->add_option("--group", f->group,
                      "Only the options of one group: paper, protocol, engine or experimental");
  options->callback([f, &action] { action = [f] { return run_options(*f); }; });
}

}  // namespace xcsfarm::cli
