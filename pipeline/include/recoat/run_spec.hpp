#pragma once
// One spec document in, one result folder out: the whole job that `recoat run` and the server's
// workers do, for every kind (recoating, packing, custom). Files are written under temporary
// names and renamed at the end, so a folder never holds a half-written file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "recoat/settled_bed_folder.hpp"

namespace recoat {

// What a spec asks for, known before it runs: the server's admission limits use it.
struct SpecPlan {
  std::string kind;             // "recoating", "packing" or "custom"
  std::string name;             // the spec's "name" (may be empty)
  std::size_t particles = 0;    // particles the run starts with
  double time_step = 0.0;       // [s] the step the run will use
  double max_steps = 0.0;       // upper bound of its steps
  double max_simulated_time = 0.0;  // [s] upper bound of the simulated time
  double max_particle_steps = 0.0;  // particles x max_steps: the work, for the cost limit
};
// Parses and validates the spec (throws InvalidScene naming every bad field) and plans its run
// (the engine's plan_recoating, plan_packing, plan_custom).
SpecPlan plan_spec(const nlohmann::json& doc);
// Parses text to JSON; a syntax error is an InvalidScene on field "(document)".
nlohmann::json parse_spec_document(const std::string& text);

struct RunProgress {
  std::string stage;  // e.g. "spread"
  double fraction = 0.0;  // 0..1 within the stage
  double overall = 0.0;   // 0..1 of the whole run
  std::size_t stage_index = 0, stage_count = 1;
};
// Return false to cancel: run_spec then throws Cancelled and writes nothing.
using RunProgressFn = std::function<bool(const RunProgress&)>;

struct RunOutcome {
  std::string kind;
  nlohmann::json metrics;            // the document written to metrics_file
  std::string metrics_file;          // "metrics.json" (custom: "diagnostics.json")
  std::vector<std::string> warnings;
  std::string summary;               // a few human-readable lines
  double wall_time = 0.0;            // [s]
};

// Where a recoating run keeps its checkpoint (engine CheckpointStore), as one file written
// atomically every `interval` seconds of wall clock and read back by the next run of the same
// spec with the same file: that run continues from it. Empty file: no checkpoints. Runs of the
// other kinds (seconds to minutes) keep none.
struct RunCheckpoint {
  std::filesystem::path file;
  double interval = 600;  // [s]
};

// Runs `doc` (whose source text `text` is stored in the result files) into folder `out`,
// creating it. threads < 0 keeps the spec's own thread count. A non-empty settled_beds folder
// is the settled-bed cache of recoating runs (settled_bed_folder.hpp), holding at most
// settled_beds_max_bytes (least recently used beds are evicted). The checkpoint file is left in
// place whatever happens (the caller removes it once the job has ended). Throws InvalidScene,
// UnstableRun, Cancelled, or std::exception for I/O failures.
RunOutcome run_spec(const nlohmann::json& doc, const std::string& text, const std::filesystem::path& out,
                    int threads, const RunProgressFn& progress = {},
                    const std::filesystem::path& settled_beds = {},
                    std::uintmax_t settled_beds_max_bytes = SettledBedFolder::kDefaultMaxBytes,
                    const RunCheckpoint& checkpoint = {});

}  // namespace recoat
