#pragma once
// The two ways the engine refuses to go on: a scene that is not valid (before any work is
// done), and a run that became unstable (stopped with a diagnosis, no results written).
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace recoat {

struct FieldError {
  std::string field;    // path, e.g. "particles[3].radius" or "interactions[0].normal.stiffness"
  std::string value;    // the offending value as text
  std::string allowed;  // the allowed range, e.g. "> 0" or "<= 3.85e-06 (0.2*sqrt(m_min/k_N))"
};

class InvalidScene : public std::invalid_argument {
 public:
  explicit InvalidScene(std::vector<FieldError> errors);
  const std::vector<FieldError>& errors() const noexcept { return errors_; }

 private:
  std::vector<FieldError> errors_;
};

struct Diagnosis {
  std::string check;                   // "non_finite", "overlap", "kinetic_energy"
  std::uint64_t step = 0;
  double time = 0.0;                   // [s]
  std::vector<std::uint64_t> particle_ids;  // stable ids of the particles involved
  std::string message;                 // what was seen, with numbers
  std::string hint;                    // what to try, e.g. the time-step bound
};

class UnstableRun : public std::runtime_error {
 public:
  explicit UnstableRun(Diagnosis d);
  const Diagnosis& diagnosis() const noexcept { return diagnosis_; }

 private:
  Diagnosis diagnosis_;
};

// Thrown out of Simulation::run when the progress callback asks to stop.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("run cancelled") {}
};

}  // namespace recoat
