#pragma once
// JSON <-> engine: a recoating spec (schemas/recoating-spec.schema.json) into a RecoatingSpec,
// with every bad field reported by JSON path, value and allowed range; results into the
// metrics document (schemas/metrics.schema.json). Shared by the local runner and the server.
#include <string>

#include <nlohmann/json.hpp>

#include "recoat/custom_run.hpp"
#include "recoat/packing_run.hpp"
#include "recoat/recoating.hpp"

namespace recoat {

// A spec's text as JSON, strictly: throws InvalidScene naming a duplicate key by its path (the
// second one), a number beyond the double range by its path, or a syntax error by line and
// column, never in the JSON library's words.
nlohmann::json parse_json_document(const std::string& text);

// Throws InvalidScene listing every problem (paths such as "contact.surface_energy").
RecoatingSpec parse_recoating_spec(const nlohmann::json& spec);
// Parses text first; a syntax error is reported as field "(document)" with the position.
RecoatingSpec parse_recoating_spec_text(const std::string& text);

// The spec's "kind" ("recoating" when absent); throws InvalidScene for an unknown kind.
std::string spec_kind(const nlohmann::json& spec);
// The `custom` kind: explicit particles, walls, gravity, duration (schemas/custom-spec.schema.json).
CustomSpec parse_custom_spec(const nlohmann::json& spec);
nlohmann::json custom_json(const CustomResult& result, const struct RunInfo& run);
// The `packing` kind: pour, settle, packing fraction against height (schemas/packing-spec.schema.json).
PackingSpec parse_packing_spec(const nlohmann::json& spec);
nlohmann::json packing_json(const PackingResult& result, const struct RunInfo& run);

struct RunInfo {
  double wall_time = 0.0;  // [s]
  int threads = 0;
};
nlohmann::json metrics_json(const RecoatingResult& result, const RunInfo& run);
nlohmann::json layer_metrics_json(const LayerMetrics& m);  // the layer part alone (recoat analyze)
nlohmann::json errors_json(const std::vector<FieldError>& errors);

}  // namespace recoat
