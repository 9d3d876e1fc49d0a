#pragma once
// Structured log: one JSON object per line on stderr, {"ts": ..., "event": ..., ...}.
#include <string>

#include <nlohmann/json.hpp>

namespace recoat::server {

std::string utc_now_iso8601();  // 2026-12-13T20:49:39.123Z
void log_event(const std::string& event, nlohmann::json fields = nlohmann::json::object());

}  // namespace recoat::server
