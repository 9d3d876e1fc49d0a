#pragma once
// The job service over HTTP, for the command line: one call per route, responses as JSON, and
// HTTP failures as ClientError carrying the problem document and an exit code for scripts.
#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

namespace httplib {
class Client;
}

namespace recoat::client {

// Exit codes of recoat-client (also listed by --help).
enum Exit : int {
  ok = 0,
  failure = 1,        // anything else
  usage = 2,          // bad command line, or the server refused the spec (4xx)
  job_failed = 3,
  job_cancelled = 4,
  not_found = 5,
  unreachable = 6,    // no connection, or a 5xx other than a full queue
  bad_checksum = 7,
  queue_full = 8,     // 503 after the retries
};

struct ClientError : std::runtime_error {
  ClientError(int exit_code, int http_status, std::string message, nlohmann::json problem_doc = nullptr)
      : std::runtime_error(std::move(message)), exit(exit_code), status(http_status), problem(std::move(problem_doc)) {}
  int exit;
  int status;  // HTTP status, 0 without a response
  nlohmann::json problem;
};

class ServiceClient {
 public:
  ServiceClient(const std::string& server, const std::string& token);  // server: http://host:port
  ~ServiceClient();

  // POST /v1/jobs; 503 is retried after Retry-After up to `retries` times.
  // *created (if given): false when the server answered with an earlier job of the same key (200).
  nlohmann::json submit(const std::string& spec_text, const std::string& idempotency_key = "", int retries = 0,
                        bool* created = nullptr);
  nlohmann::json job(const std::string& id);
  nlohmann::json list(const std::string& state, int limit, const std::string& page_token);
  nlohmann::json metrics(const std::string& id);
  nlohmann::json files(const std::string& id);
  nlohmann::json cancel(const std::string& id);  // the job after DELETE, or null when deleted
  // Downloads one file to `to` through a temporary name, renamed only when its SHA-256 is
  // `expected_sha256` (else ClientError bad_checksum, and nothing is left behind).
  void download(const std::string& href, const std::filesystem::path& to, const std::string& expected_sha256);

 private:
  nlohmann::json get_json(const std::string& path);
  std::unique_ptr<httplib::Client> http_;
  std::string server_;
};

}  // namespace recoat::client
