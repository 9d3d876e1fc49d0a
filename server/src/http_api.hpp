#pragma once
// The REST API under /v1 (cpp-httplib): routes, problem+json errors, auth, request logs, file
// serving. With connections.cpp the only code that includes httplib.h; it only translates
// between HTTP and the JobService.
#include <chrono>
#include <memory>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include "job_service.hpp"

namespace recoat::server {

// How connections are served (connections.hpp).
struct ConnectionLimits {
  int max_connections = 256;
  std::chrono::milliseconds request_timeout{10000};  // line + headers + body of one request
  std::chrono::milliseconds idle_timeout{5000};      // between requests on a keep-alive connection
  std::chrono::milliseconds write_timeout{5000};     // for each send to make progress
  int max_requests_per_connection = 1000;
};

struct HttpConfig {
  std::string host = "127.0.0.1";
  int port = 8080;                    // 0: any free port
  std::size_t max_body_bytes = 1 << 20;
  std::string token;                  // non-empty: every route but /v1/health needs "Bearer <token>"
  ConnectionLimits connections;
};

class BoundedServer;

class HttpApi {
 public:
  HttpApi(JobService& service, HttpConfig config);
  ~HttpApi();
  int bind();   // returns the bound port; throws std::runtime_error
  void serve();  // blocks until stop()
  void stop();

 private:
  void routes();
  std::string allowed_methods(const std::string& path) const;
  JobService& service_;
  HttpConfig config_;
  std::unique_ptr<BoundedServer> http_;
  std::vector<std::pair<std::regex, std::string>> route_methods_;  // pattern, method
};

}  // namespace recoat::server
