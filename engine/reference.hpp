#pragma once
// What the descriptions of the configuration structs (core/fields.hpp) give users: the study
// manifest's JSON Schema (configs/manifest.schema.json) and the options reference
// (docs/OPTIONS.md). Both files are this code's output, checked by a test that fails when either
// differs from what the current build writes (`make reference` rewrites them).

#include <nlohmann/json.hpp>
#include <string>

namespace xcsfarm::engine {

// The JSON Schema (draft 2020-12) of a study manifest (engine/manifest.hpp); $defs/trialConfig is
// the trial configuration of `xcsf-arm trial --config`, $defs/armObject an arm file.
nlohmann::json manifest_schema();

// The options reference as Markdown: every field of the trial configuration and of arm files,
// with its type, default, allowed values, unit, group and meaning; the rules across fields; the
// experimental switches in one list.
std::string options_reference();

// The same rows as JSON, one object per field: pointer, type, default, allowed, unit, group, doc.
nlohmann::json options_reference_json();

}  // namespace xcsfarm::engine
