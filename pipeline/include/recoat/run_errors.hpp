#pragma once
// Why a run failed, in one line for its user: shared by the server's local executor and by
// `recoat run --outcome` (the run a Slurm job does), so a job fails with the same words
// whichever executor ran it.
#include <exception>
#include <string>
#include <vector>

#include "recoat/errors.hpp"

namespace recoat {

// The first five field errors ("field = value (allowed: ...)"), and how many more there are.
std::string describe_field_errors(const std::vector<FieldError>& errors);

// "unstable run: <diagnosis>", "invalid spec: <fields>", or the error's own text. Not for
// Cancelled (a stop, not a failure).
std::string describe_run_failure(std::exception_ptr error);

}  // namespace recoat
