#pragma once
// The connection layer under the REST API. cpp-httplib parses each request and runs the
// handlers (Server::process_request), but connections are accepted and served here, so that
// slow or hostile clients cannot starve the server:
// - every connection has a thread of its own from the moment it is accepted, up to
//   max_connections at once; one beyond that gets a 503 and is closed at once;
// - a request's line, headers and body must all arrive within request_timeout of its first
//   byte, however slowly they trickle in (httplib alone bounds each read, not the total);
// - an idle keep-alive connection is closed after idle_timeout, and each send must progress
//   within write_timeout.
// Before httplib.h: it includes <resolv.h>, whose _res macro breaks Eigen (via the engine headers).
#include "http_api.hpp"  // ConnectionLimits

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <set>

namespace recoat::server {

// True in a handler (the error handler, say) when this thread's request ran out of
// request_timeout while it was being read.
bool request_timed_out();
// Ends this thread's connection after the current response: its framing cannot be trusted (a
// malformed request) or its body was never read (a request refused before it).
void close_after_this_request();

class BoundedServer : public httplib::Server {
 public:
  explicit BoundedServer(ConnectionLimits limits) : limits_(limits) {}
  ~BoundedServer() override;
  // Accepts and serves connections on the socket bound by bind_to_port / bind_to_any_port
  // until stop_serving(); returns once every connection has ended.
  void serve();
  void stop_serving() { stopping_ = true; }
  const ConnectionLimits& limits() const { return limits_; }

 private:
  void serve_connection(int sock);
  void refuse(int sock);
  void close_connection(int sock);

  ConnectionLimits limits_;
  std::atomic<bool> stopping_{false};
  std::mutex mutex_;  // open_, and closing a socket: a listed descriptor is never a reused one
  std::condition_variable all_closed_;
  std::set<int> open_;
};

}  // namespace recoat::server
