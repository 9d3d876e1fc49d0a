#pragma once
// The words the service fails a job with (recoat/run_errors.hpp), plus what only the server
// can see: a full data folder.
#include <exception>
#include <filesystem>
#include <string>

#include "recoat/run_errors.hpp"

namespace recoat::server {

std::string short_number(double x);  // %g

// describe_run_failure(error), prefixed with "no space left in the data folder (N bytes free)"
// when errno says ENOSPC or the folder has under 1 MiB free: writers report a full disk in their
// own words (HDF5, a stream, SQLite). Call right after the failure (errno).
std::string describe_run_failure(std::exception_ptr error, const std::filesystem::path& data_dir);

}  // namespace recoat::server
