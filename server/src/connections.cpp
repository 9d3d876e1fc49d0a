#include "connections.hpp"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <thread>

#include "log.hpp"

namespace recoat::server {
namespace {

thread_local bool timed_out = false;  // the current request's deadline passed while reading
thread_local bool close_after = false;  // close_after_this_request() was called

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// Waits until the socket is ready for `events`, at most `timeout` (0 or less: just looks).
bool ready(int sock, short events, milliseconds timeout) {
  pollfd p{sock, events, 0};
  const auto end = Clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<milliseconds>(end - Clock::now()).count();
    const int n = ::poll(&p, 1, static_cast<int>(std::max<long long>(left, 0)));
    if (n > 0) return true;
    if (n == 0 || errno != EINTR) return false;
  }
}

std::string address_text(const sockaddr_storage& a, int& port) {
  char buf[INET6_ADDRSTRLEN] = "";
  if (a.ss_family == AF_INET) {
    const auto& v4 = reinterpret_cast<const sockaddr_in&>(a);
    ::inet_ntop(AF_INET, &v4.sin_addr, buf, sizeof buf);
    port = ntohs(v4.sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto& v6 = reinterpret_cast<const sockaddr_in6&>(a);
    ::inet_ntop(AF_INET6, &v6.sin6_addr, buf, sizeof buf);
    port = ntohs(v6.sin6_port);
  }
  return buf;
}

// A buffered socket stream whose reads all end at one deadline, set anew for each request.
class DeadlineStream final : public httplib::Stream {
 public:
  DeadlineStream(int sock, milliseconds write_timeout) : sock_(sock), write_timeout_(write_timeout) {}
  void set_deadline(Clock::time_point t) { deadline_ = t; }
  bool buffered() const { return begin_ < end_; }

  bool is_readable() const override { return buffered() || ready(sock_, POLLIN, left()); }
  bool is_writable() const override { return ready(sock_, POLLOUT, write_timeout_); }
  ssize_t read(char* ptr, size_t size) override {
    if (!buffered()) {
      if (!ready(sock_, POLLIN, left())) {
        timed_out = Clock::now() + milliseconds(2) >= deadline_;  // poll counts whole milliseconds
        return -1;
      }
      ssize_t n;
      do n = ::recv(sock_, buffer_, sizeof buffer_, 0);
      while (n < 0 && errno == EINTR);
      if (n <= 0) return n;
      begin_ = 0;
      end_ = static_cast<std::size_t>(n);
    }
    const std::size_t k = std::min(size, end_ - begin_);
    std::memcpy(ptr, buffer_ + begin_, k);
    begin_ += k;
    return static_cast<ssize_t>(k);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    ssize_t n;
    do n = ::send(sock_, ptr, size, MSG_NOSIGNAL);
    while (n < 0 && errno == EINTR);
    return n;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (::getpeername(sock_, reinterpret_cast<sockaddr*>(&a), &len) == 0) ip = address_text(a, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (::getsockname(sock_, reinterpret_cast<sockaddr*>(&a), &len) == 0) ip = address_text(a, port);
  }
  socket_t socket() const override { return sock_; }

 private:
  milliseconds left() const { return std::chrono::duration_cast<milliseconds>(deadline_ - Clock::now()); }
  int sock_;
  milliseconds write_timeout_;
  Clock::time_point deadline_ = Clock::now();
  char buffer_[4096];
  std::size_t begin_ = 0, end_ = 0;
};

constexpr milliseconds kPollSlice{100};  // how often blocked waits look at the stop flag

}  // namespace

bool request_timed_out() { return timed_out; }
void close_after_this_request() { close_after = true; }

BoundedServer::~BoundedServer() {
  stop_serving();
  if (svr_sock_ != INVALID_SOCKET) ::close(svr_sock_.exchange(INVALID_SOCKET));
}

void BoundedServer::serve() {
  const int listener = svr_sock_;
  if (listener == INVALID_SOCKET) throw std::logic_error("BoundedServer::serve before bind");
  // httplib listens with a backlog of 5; a burst of clients would then wait for SYN retries.
  ::listen(listener, std::max(64, 2 * limits_.max_connections));
  while (!stopping_) {
    if (!ready(listener, POLLIN, kPollSlice)) continue;
    const int sock = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (sock < 0) {
      if (errno == EMFILE || errno == ENFILE) std::this_thread::sleep_for(kPollSlice);  // let some close
      continue;
    }
    // httplib sends a response's head and body in separate writes: with Nagle's algorithm the
    // body then waits for the client's delayed ACK (40 ms on Linux, measured with bench/load.sh).
    const int on = 1;
    ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    {
      std::lock_guard lock(mutex_);
      if (static_cast<int>(open_.size()) >= limits_.max_connections) {
        refuse(sock);
        continue;
      }
      open_.insert(sock);
    }
    try {
      std::thread([this, sock] { serve_connection(sock); }).detach();
    } catch (const std::system_error&) {  // no thread to be had: refuse like a full house
      std::lock_guard lock(mutex_);
      open_.erase(sock);
      refuse(sock);
    }
  }
  // Stopping: connections get a moment to finish their request, then are cut.
  std::unique_lock lock(mutex_);
  if (!all_closed_.wait_for(lock, std::chrono::seconds(2), [&] { return open_.empty(); }))
    for (int sock : open_) ::shutdown(sock, SHUT_RDWR);
  all_closed_.wait(lock, [&] { return open_.empty(); });
}

// Called with mutex_ held.
void BoundedServer::refuse(int sock) {
  const std::string body =
      "{\"type\": \"urn:recoat:problem:too-many-connections\", \"title\": \"Too many connections\", "
      "\"status\": 503, \"detail\": \"the server serves at most " +
      std::to_string(limits_.max_connections) + " connections at once (--max-connections); retry shortly\"}\n";
  const std::string response = "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/problem+json\r\n"
                               "Retry-After: 1\r\nConnection: close\r\nContent-Length: " +
                               std::to_string(body.size()) + "\r\n\r\n" + body;
  [[maybe_unused]] const ssize_t n = ::send(sock, response.data(), response.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::close(sock);
  log_event("refused", {{"reason", "connection limit"}, {"max_connections", limits_.max_connections}});
}

void BoundedServer::close_connection(int sock) {
  std::lock_guard lock(mutex_);
  open_.erase(sock);
  ::close(sock);
  if (open_.empty()) all_closed_.notify_all();
}

void BoundedServer::serve_connection(int sock) {
  DeadlineStream stream(sock, limits_.write_timeout);
  const std::function<void(httplib::Request&)> no_setup = [](httplib::Request&) {};
  try {
    for (int served = 0; served < limits_.max_requests_per_connection && !stopping_; ++served) {
      // Idle until the next request starts (a pipelined one may already be buffered).
      bool arrived = stream.buffered();
      for (auto idle = milliseconds(0); !arrived && idle < limits_.idle_timeout && !stopping_; idle += kPollSlice)
        arrived = ready(sock, POLLIN, std::min(kPollSlice, limits_.idle_timeout - idle));
      if (!arrived) break;
      stream.set_deadline(Clock::now() + limits_.request_timeout);
      timed_out = close_after = false;
      const bool last = served + 1 == limits_.max_requests_per_connection || stopping_;
      bool closed = false;
      if (!process_request(stream, last, closed, no_setup) || closed || close_after) break;
    }
  } catch (const std::exception& e) {  // the handlers catch their own; this is httplib's or ours
    log_event("error", {{"where", "connection"}, {"what", e.what()}});
  }
  close_connection(sock);
}

}  // namespace recoat::server
