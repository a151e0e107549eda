#include "engine/reference.hpp"

#include <sstream>
#include <utility>
#include <vector>

#include "core/fields_schema.hpp"
#include "core/input_file.hpp"
#include "engine/manifest.hpp"
#include "engine/trial_config.hpp"

namespace xcsfarm::engine {
namespace {

constexpr const char* kNamePattern = "^[A-Za-z0-9_][A-Za-z0-9._-]{0,99}(?![\\s\\S])";

// Rules of a manifest that a schema cannot state, beyond the trial configuration's cross rules.
static_assert(kMaxExperimentRecordBytes == 4.0 * (1 << 30) && kMaxJsonFileBytes == 16 * kMiB,
              "the limits below are stated in words");
constexpr const char* kManifestRules[] = {
    "an arm file path must name an existing, valid arm file (relative paths resolve against the "
    "manifest's directory)",
    "an arm's joint names are unique, every min is below its max, at least one joint is active "
    "and the segment lengths add up to more than 0",
    "an arm merge patch in an override must give a whole arm unless the base's arm is an object",
    "experiment names are unique after the sweep's expansion, also ignoring case (each names a "
    "directory, and on a case-insensitive file system n500 and N500 would be one), and the "
    "expanded names (name_<token>-<value>...) at most 100 safe characters",
    "the records of one experiment's trials need at most 4 GiB together (merging results.h5 reads "
    "them at once); the "
    "memory rule of a trial is reported at the field of its largest part (/iterations for the "
    "curve and test points, /xcsf/max_population, /test/tasks or /movement/steps)",
    "a manifest or arm file is at most 16 MiB and holds no NUL byte",
    "a sweep pointer names a parameter of the resolved configuration of the base and of every "
    "experiment (e.g. /arm/joints/3/max for a 7-joint arm, given by name or not at all) and does "
    "not lie inside another swept pointer",
    "each experiment is valid before the sweep replaces its values, and each swept value gives a "
    "valid configuration (only the pointers listed under sweep are typed)",
    "numbers are finite (a JSON number too large for a double, e.g. 1e400, is rejected)",
    "a manifest expands to at most 10000 experiments (those listed, times every combination of "
    "the sweep's values) and at most 100000 trials in all (experiments x trials)",
};
static_assert(kMaxExperiments == 10'000 && kMaxStudyTrials == 100'000,
              "the rule above states the caps");

// Every rule across fields of the trial configuration, as "/pointer rule".
std::vector<std::pair<std::string, std::string>> trial_rules() {
  std::vector<std::pair<std::string, std::string>> rules;
  cross_rule_texts<TrialConfig>("", rules);
  return rules;
}

// The typed sweep pointers: every field of the trial configuration and of its nested objects
// (an arm is swept whole or by pointers into it, which the engine checks).
template <DescribedStruct T>
void add_sweep_pointers(SchemaBuilder& b, const std::string& prefix, nlohmann::json& properties) {
  const T defaults = default_instance<T>();
  for_each_field(defaults, [&](const auto& m, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(m)>;
    const std::string pointer = prefix + "/" + f.key();
    nlohmann::json items;
    if constexpr (sizeof...(codec) == 1) {
      items = fields_detail::CodecOf<decltype(codec)...>::type::schema(b);
    } else if constexpr (DescribedStruct<M>) {
      items = b.object_ref<M>();
    } else {
      items = SchemaBuilder::ref(std::string(Described<T>::kName) + "/properties/" + f.key());
    }
    if (pointer == "/seed") {
      properties[pointer] = {
          {"not", nlohmann::json::object()},
          {"description",
           "The seed cannot be swept: every trial's seed derives from the manifest's /seed."}};
      return;
    }
    properties[pointer] = {{"type", "array"},
                           {"minItems", 1},
                           {"maxItems", kMaxExperiments},
                           {"uniqueItems", true},
                           {"items", items}};
    if constexpr (sizeof...(codec) == 0 && DescribedStruct<M>) {
      add_sweep_pointers<M>(b, pointer, properties);
    }
  });
}

std::string schema_description() {
  std::string text =
      "A study manifest for `xcsf-arm validate` and `xcsf-arm run` (docs/USER_GUIDE.md; "
      "docs/OPTIONS.md lists every option). Written by `xcsf-arm schema` from the engine's own "
      "option descriptions. Editors: the engine rejects unknown keys, \"$schema\" included, so "
      "map manifests to this schema in the editor's settings; in VS Code "
      "(.vscode/settings.json): \"json.schemas\": [{\"fileMatch\": [\"/configs/*.json\", "
      "\"/configs/paper/*.json\"], \"url\": \"./configs/manifest.schema.json\"}]. "
      "`xcsf-arm validate` is the authority and also checks what a schema cannot:";
  for (const auto& [pointer, rule] : trial_rules()) text += " " + pointer + " " + rule + ";";
  for (const char* rule : kManifestRules) text += std::string(" ") + rule + ";";
  text.back() = '.';
  return text;
}

std::string escape_cell(std::string text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') out += '\\';
    if (c == '\n') {
      out += ' ';
      continue;
    }
    out += c;
  }
  return out;
}

std::string code(const std::string& text) {
  return text.empty() ? "" : "`" + text + "`";
}

void table(std::ostringstream& out, const std::vector<ReferenceRow>& rows) {
  out << "| key | type | default | allowed | unit | group | meaning |\n"
      << "| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const ReferenceRow& r : rows) {
    std::string doc = r.doc;
    if (!r.note.empty()) doc += ". " + r.note;
    out << "| " << code(r.pointer) << " | " << escape_cell(r.type) << " | "
        << escape_cell(code(r.default_value)) << " | " << escape_cell(r.allowed) << " | "
        << escape_cell(r.unit) << " | " << (r.object ? "" : group_name(r.group)) << " | "
        << escape_cell(doc) << " |\n";
  }
  out << "\n";
}

// The rows of one object: its direct fields, with nested objects' fields in their own sections.
std::vector<ReferenceRow> section(const std::vector<ReferenceRow>& all, const std::string& prefix) {
  std::vector<ReferenceRow> out;
  for (const ReferenceRow& r : all) {
    if (r.pointer.rfind(prefix + "/", 0) != 0) continue;
    if (r.pointer.find('/', prefix.size() + 1) != std::string::npos) continue;
    out.push_back(r);
  }
  return out;
}

}  // namespace

nlohmann::json manifest_schema() {
  SchemaBuilder b;
  const nlohmann::json trial = b.object_ref<TrialConfig>();
  nlohmann::json sweep = nlohmann::json::object();
  add_sweep_pointers<TrialConfig>(b, "", sweep);
  nlohmann::json defs = b.defs();
  const nlohmann::json no_seed = {
      {"not", nlohmann::json::object()},
      {"description",
       "Not allowed in a manifest: every trial's seed is set from the manifest's /seed."}};
  defs["trialConfigPatch"]["properties"]["seed"] = no_seed;
  defs["trialConfigPatch"]["description"] =
      "An experiment's override: a JSON merge patch (RFC 7386) of the base. Every key of the "
      "trial configuration except seed; null removes a key; objects merge key by key, arrays and "
      "other values replace.";

  nlohmann::json properties = {
      {"study",
       {{"type", "string"},
        {"pattern", kNamePattern},
        {"description",
         "The study's name, used as its directory name (results/<study>/): 1 to 100 of A-Z a-z "
         "0-9 . _ -, not starting with . or -."}}},
      {"seed",
       {{"type", "integer"},
        {"description",
         "The study seed; every trial's seed derives from it, the experiment's name and the trial "
         "index."},
        {"default", 1},
        {"minimum", 0},
        {"maximum", std::numeric_limits<std::uint64_t>::max()}}},
      {"trials",
       {{"type", "integer"},
        {"description",
         "Trials per experiment (paper: 20); a study has at most 100000 trials in all "
         "(experiments x trials)."},
        {"default", 20},
        {"minimum", 1},
        {"maximum", kMaxTrials}}},
      {"shared_seeds",
       {{"type", "boolean"},
        {"description",
         "true: trial k of every experiment gets the same seed (the same test tasks, babbling "
         "goals and noise streams), for baselines paired within the study; false: each "
         "experiment's seeds derive from its name as well."},
        {"default", false}}},
      {"base",
       {{"$ref", trial["$ref"]},
        {"properties", {{"seed", no_seed}}},
        {"description",
         "The base trial configuration every experiment starts from (default: the paper's)."}}},
      {"experiments",
       {{"type", "array"},
        {"minItems", 1},
        {"maxItems", kMaxExperiments},
        {"description",
         "Named overrides of the base; default: one experiment named \"base\" (or, with a sweep, "
         "one per combination). Names must be unique after expansion; at most 10000 "
         "experiments, also after expansion."},
        {"items",
         {{"type", "object"},
          {"additionalProperties", false},
          {"required", {"name"}},
          {"properties",
           {{"name",
             {{"type", "string"},
              {"pattern", kNamePattern},
              {"description",
               "The experiment's name (a file name): 1 to 100 of A-Z a-z 0-9 . _ -, not "
               "starting with . or -. A sweep appends _<last pointer token>-<value> per swept "
               "path."}}},
            {"config", SchemaBuilder::ref("trialConfigPatch")}}}}}}},
      {"sweep",
       {{"type", "object"},
        {"description",
         "A grid: every experiment (or the base alone) is crossed with every combination of "
         "values at these JSON pointers into the trial configuration (paths in sorted order, the "
         "last varying fastest). Keys are JSON pointers (RFC 6901), values non-empty arrays of "
         "distinct values (500 and 500.0 are one value). A swept value replaces the value at its "
         "pointer in each experiment's resolved configuration (defaults filled in, a built-in or "
         "file arm inline), so /arm/velocity_limit can be swept with the default arm."},
        {"propertyNames", {{"pattern", "^(/([^/~]|~[01])*)+$"}}},
        {"properties", sweep},
        {"additionalProperties",
         {{"type", "array"},
          {"minItems", 1},
          {"maxItems", kMaxExperiments},
          {"uniqueItems", true}}}}}};
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"$id", "https://xcsf-arm.example/configs/manifest.schema.json"},
          {"title", "xcsf-arm study manifest"},
          {"description", schema_description()},
          {"type", "object"},
          {"additionalProperties", false},
          {"required", {"study"}},
          {"properties", properties},
          {"$defs", defs}};
}

nlohmann::json options_reference_json() {
  nlohmann::json out = nlohmann::json::array();
  const auto add = [&](const std::string& document, const std::vector<ReferenceRow>& rows) {
    for (const ReferenceRow& r : rows) {
      out.push_back({{"document", document},
                     {"pointer", r.pointer},
                     {"type", r.type},
                     {"default", r.default_value},
                     {"allowed", r.allowed},
                     {"unit", r.unit},
                     {"group", group_name(r.group)},
                     {"doc", r.doc},
                     {"note", r.note}});
    }
  };
  add("trial configuration", reference_rows<TrialConfig>());
  add("arm file", reference_rows<arm::ArmSpec>());
  return out;
}

std::string options_reference() {
  std::ostringstream out;
  const std::vector<ReferenceRow> trial = reference_rows<TrialConfig>();
  const std::vector<ReferenceRow> arm = reference_rows<arm::ArmSpec>();
  out << "# Options reference\n\n"
      << "<!-- Written by `xcsf-arm options` from the engine's option descriptions "
         "(engine/trial_config.hpp, learners/xcsf_options.hpp, arm/); do not edit: "
         "`make reference` rewrites it, and a test fails when it is stale. -->\n\n"
      << "Every option of a trial configuration: the `base` and each experiment's `config` of a "
         "study manifest, and `xcsf-arm trial --config FILE` (docs/USER_GUIDE.md). Every key is "
         "optional; the defaults are the paper's. Unknown keys are rejected with their JSON "
         "pointer. `xcsf-arm validate MANIFEST` checks a manifest against all of this, and "
         "configs/manifest.schema.json (`xcsf-arm schema`) gives editors the same.\n\n"
      << "Groups: **paper**, stated by the paper; **protocol**, what the paper leaves open and "
         "this engine fixes; **engine**, how the engine runs and records (no effect on what is "
         "learnt); **experimental**, research switches whose defaults are the reading the "
         "project keeps (listed again at the end, with what they do).\n\n";
  out << "## The trial configuration\n\n";
  table(out, section(trial, ""));
  for (const ReferenceRow& r : trial) {
    if (!r.object) continue;
    out << "## `" << r.pointer << "`\n\n";
    table(out, section(trial, r.pointer));
  }
  out << "## Arm files\n\n"
      << "An arm file (configs/arms/*.json) or the object form of `/arm`. A joint rotates about "
         "`axis` of its local frame, then its segment of `length` follows along the local x "
         "axis.\n\n";
  table(out, section(arm, ""));
  out << "### `/joints/N`\n\n";
  table(out, section(arm, "/joints/N"));
  out << "## Rules across fields\n\n"
      << "`xcsf-arm validate` (and every command that reads a configuration) also checks:\n\n";
  for (const auto& [pointer, rule] : trial_rules()) out << "- `" << pointer << "` " << rule << "\n";
  for (const char* rule : kManifestRules) out << "- " << rule << "\n";
  out << "\n## Experimental switches\n\n"
      << "Alternatives to the project's reading of the paper, kept so that the measurements "
         "behind that reading can be rerun (docs/REPRODUCTION.md, research/). Their defaults are "
         "the reading; a study that sets one measures an alternative, not the paper.\n\n";
  for (const std::vector<ReferenceRow>* rows : {&trial, &arm}) {
    for (const ReferenceRow& r : *rows) {
      if (r.group != FieldGroup::kExperimental) continue;
      out << "- `" << r.pointer << "` ("
          << (r.default_value.empty() ? std::string("unset by default")
                                      : "default `" + r.default_value + "`")
          << "): " << r.doc;
      if (!r.note.empty()) out << ". " << r.note;
      out << "\n";
    }
  }
  return out.str();
}

}  // namespace xcsfarm::engine
