#include "udp.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "fingertrack/core/error.h"

namespace fingertrack::stream {

UdpEndpoint resolve_osc_udp_url(const std::string& url, const std::string& where) {
  const std::string prefix = "osc.udp://";
  FT_CHECK_INPUT(url.compare(0, prefix.size(), prefix) == 0, where, "'", url,
                 "' is not an OSC UDP URL (expected osc.udp://HOST:PORT)");
  std::string rest = url.substr(prefix.size());
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  std::string host, port;
  if (!rest.empty() && rest[0] == '[') {
    const size_t close = rest.find(']');
    FT_CHECK_INPUT(close != std::string::npos && close + 1 < rest.size() && rest[close + 1] == ':', where,
                   "'", url, "': an IPv6 host needs the form [ADDRESS]:PORT");
    host = rest.substr(1, close - 1);
    port = rest.substr(close + 2);
  } else {
    const size_t colon = rest.rfind(':');
    FT_CHECK_INPUT(colon != std::string::npos, where, "'", url, "' has no port (expected osc.udp://HOST:PORT)");
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
  }
  FT_CHECK_INPUT(!host.empty(), where, "'", url, "' has no host");
  bool digits = !port.empty() && port.size() <= 5;
  for (char c : port) digits = digits && c >= '0' && c <= '9';
  FT_CHECK_INPUT(digits && std::stol(port) <= 65535, where, "'", url, "': port '", port,
                 "' is not a number in 0..65535");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &res);
  FT_CHECK_INPUT(rc == 0 && res, where, "'", url, "': cannot resolve host '", host, "' (", gai_strerror(rc), ")");
  UdpEndpoint e;
  std::memcpy(&e.addr, res->ai_addr, res->ai_addrlen);
  e.len = socklen_t(res->ai_addrlen);
  freeaddrinfo(res);
  return e;
}

std::string osc_udp_url(const UdpEndpoint& e) {
  char host[NI_MAXHOST] = "?", port[NI_MAXSERV] = "?";
  getnameinfo(reinterpret_cast<const sockaddr*>(&e.addr), e.len, host, sizeof host, port, sizeof port,
              NI_NUMERICHOST | NI_NUMERICSERV);
  const bool v6 = e.addr.ss_family == AF_INET6;
  return std::string("osc.udp://") + (v6 ? "[" : "") + host + (v6 ? "]" : "") + ":" + port;
}

int open_udp_socket(const UdpEndpoint* bind_to, const UdpEndpoint& family_of, const std::string& where,
                    int receive_buffer_bytes) {
  const int fd = socket(family_of.addr.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  FT_CHECK_INPUT(fd >= 0, where, "cannot open a UDP socket: ", std::strerror(errno));
  // FORCE passes net.core.rmem_max when the process may (root); else the kernel caps the size.
  if (receive_buffer_bytes > 0 &&
      setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &receive_buffer_bytes, sizeof receive_buffer_bytes) != 0)
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
  if (bind_to && bind(fd, reinterpret_cast<const sockaddr*>(&bind_to->addr), bind_to->len) != 0) {
    const int err = errno;
    close(fd);
    throw core::InputError(where, "cannot listen on " + osc_udp_url(*bind_to) + ": " + std::strerror(err));
  }
  return fd;
}

UdpEndpoint bound_endpoint(int fd) {
  UdpEndpoint e;
  e.len = sizeof e.addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&e.addr), &e.len);
  return e;
}

int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace fingertrack::stream
