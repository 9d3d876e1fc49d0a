#pragma once
// The REST API under /v1 (cpp-httplib): routes, problem+json errors, auth, request logs, file
// serving. The only code that includes httplib.h; it only translates between HTTP and the
// JobService.
#include <memory>
#include <string>

#include "job_service.hpp"

namespace httplib {
class Server;
}

namespace recoat::server {

struct HttpConfig {
  std::string host = "127.0.0.1";
  int port = 8080;                    // 0: any free port
  std::size_t max_body_bytes = 1 << 20;
  std::string token;                  // non-empty: every route but /v1/health needs "Bearer <token>"
};

class HttpApi {
 public:
  HttpApi(JobService& service, HttpConfig config);
  ~HttpApi();
  int bind();   // returns the bound port; throws std::runtime_error
  void serve();  // blocks until stop()
  void stop();

 private:
  void routes();
  JobService& service_;
  HttpConfig config_;
  std::unique_ptr<httplib::Server> http_;
};

}  // namespace recoat::server
