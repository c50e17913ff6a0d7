// A loopback TCP port that nothing listens on right now: bind port 0, read back the port
// the kernel chose, close. For servers a test starts later and for addresses that must
// refuse connections. Another process could take the port in between (the kernel picks
// ephemeral ports from a wide range, so a clash is rare). 0 when no socket could be
// bound; a server given port 0 picks its own, a client cannot connect to it.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace radarplace::testing_util {

inline int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);
  return port;
}

}  // namespace radarplace::testing_util
