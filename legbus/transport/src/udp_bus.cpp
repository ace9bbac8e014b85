// The udp leg bus (udp_bus.hpp).
#include "asv/legbus/udp_bus.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <linux/ethtool.h>
#include <linux/sockios.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace asv::legbus {
namespace {

std::string err(const char* call) { return std::string(call) + ": " + std::strerror(errno); }

sockaddr_in address(const std::string& group, uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  inet_pton(AF_INET, group.c_str(), &a.sin_addr);
  return a;
}

// The driver of a network device ("veth", "virtio_net", ...), empty when unknown.
std::string driver_of(int fd, const char* name) {
  ethtool_drvinfo info{};
  info.cmd = ETHTOOL_GDRVINFO;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, name, IFNAMSIZ - 1);
  ifr.ifr_data = reinterpret_cast<char*>(&info);
  if (ioctl(fd, SIOCETHTOOL, &ifr) != 0) return {};
  return info.driver;
}

}  // namespace

double wall_time() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string private_network_problem(const BusSpec& spec) {
  const std::string where = "udp bus " + spec.canonical() + ": ";
  const std::string fix =
      "; run it inside the set's private network namespace (./asv up, ./asv can; docs/legbus-transports.md)";
  struct stat self {
  }, init{};
  if (stat("/proc/self/ns/net", &self) == 0 && stat("/proc/1/ns/net", &init) == 0 && self.st_ino == init.st_ino &&
      self.st_dev == init.st_dev)
    return where + "refused on the host network (this process shares pid 1's network namespace)" + fix;
  // pid 1's namespace is unreadable from an unprivileged user namespace: judge by the route to the group
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return where + err("socket");
  const sockaddr_in to = address(spec.group, spec.send_port());
  if (connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) != 0) {
    const std::string e = err("connect");
    close(fd);
    return where + "no route to the group (" + e + "): the namespace needs `ip route add 224.0.0.0/4 dev lo`" + fix;
  }
  sockaddr_in src{};
  socklen_t len = sizeof src;
  getsockname(fd, reinterpret_cast<sockaddr*>(&src), &len);
  const uint32_t h = ntohl(src.sin_addr.s_addr);
  std::string problem;
  if (h != 0 && (h >> 24) != 127) {
    ifaddrs* ifs = nullptr;
    std::string dev;
    bool loopback = false;
    if (getifaddrs(&ifs) == 0) {
      for (ifaddrs* i = ifs; i; i = i->ifa_next)
        if (i->ifa_addr && i->ifa_addr->sa_family == AF_INET &&
            reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr == src.sin_addr.s_addr) {
          dev = i->ifa_name;
          loopback = (i->ifa_flags & IFF_LOOPBACK) != 0;
        }
      freeifaddrs(ifs);
    }
    const std::string drv = dev.empty() ? "" : driver_of(fd, dev.c_str());
    if (!loopback && drv != "veth") {
      char a[INET_ADDRSTRLEN] = "?";
      inet_ntop(AF_INET, &src.sin_addr, a, sizeof a);
      problem = where + "refused: the route to " + spec.group + " leaves through " + (dev.empty() ? "?" : dev) +
                " (source " + a + (drv.empty() ? "" : ", driver " + drv) +
                "), a device that reaches other machines; accepted are loopback and veth routes" + fix;
    }
  }
  close(fd);
  return problem;
}

// ------------------------------------------------------------------------------------ sockets

UdpSockets::UdpSockets(const std::string& group, uint16_t rx_port, uint16_t tx_port, int ttl, int receive_buffer)
    : buf_(kMaxDatagram + 1) {
  const std::string where = "udp " + group + ":" + std::to_string(rx_port) + ": ";
  auto fail = [&](const char* call) {
    const std::string e = err(call);
    if (rx_ >= 0) close(rx_);
    if (tx_ >= 0) close(tx_);
    throw std::runtime_error(where + e);
  };
  const int one = 1, zero = 0;
  rx_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (rx_ < 0) fail("socket");
  if (setsockopt(rx_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) fail("setsockopt(SO_REUSEADDR)");
  if (setsockopt(rx_, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one) != 0) fail("setsockopt(SO_REUSEPORT)");
  if (receive_buffer > 0 && setsockopt(rx_, SOL_SOCKET, SO_RCVBUFFORCE, &receive_buffer, sizeof receive_buffer) != 0)
    setsockopt(rx_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);  // unprivileged: capped
  if (setsockopt(rx_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) fail("setsockopt(SO_TIMESTAMPNS)");
  if (setsockopt(rx_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0) fail("setsockopt(SO_RXQ_OVFL)");
  // bound to the group (not INADDR_ANY): only datagrams sent to this group arrive here
  const sockaddr_in rx_addr = address(group, rx_port);
  if (bind(rx_, reinterpret_cast<const sockaddr*>(&rx_addr), sizeof rx_addr) != 0) fail("bind");
  ip_mreq mreq{};
  mreq.imr_multiaddr = rx_addr.sin_addr;
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(rx_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) fail("setsockopt(IP_ADD_MEMBERSHIP)");
  setsockopt(rx_, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero);

  tx_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (tx_ < 0) fail("socket");
  const unsigned char t = static_cast<unsigned char>(ttl), loop = 1;
  if (setsockopt(tx_, IPPROTO_IP, IP_MULTICAST_TTL, &t, sizeof t) != 0) fail("setsockopt(IP_MULTICAST_TTL)");
  if (setsockopt(tx_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) fail("setsockopt(IP_MULTICAST_LOOP)");
  const sockaddr_in tx_addr = address(group, tx_port);
  if (connect(tx_, reinterpret_cast<const sockaddr*>(&tx_addr), sizeof tx_addr) != 0) fail("connect");
}

UdpSockets::~UdpSockets() {
  if (rx_ >= 0) close(rx_);
  if (tx_ >= 0) close(tx_);
}

int UdpSockets::effective_receive_buffer() const {
  int v = 0;
  socklen_t len = sizeof v;
  getsockopt(rx_, SOL_SOCKET, SO_RCVBUF, &v, &len);
  return v;
}

bool UdpSockets::send(const uint8_t* data, std::size_t size, Refuse& why) {
  const ssize_t n = ::send(tx_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(size)) return true;
  why = (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) ? Refuse::QueueFull : Refuse::Io;
  return false;
}

int UdpSockets::read(Datagram& d) {
  iovec iov{buf_.data(), buf_.size()};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = recvmsg(rx_, &msg, MSG_DONTWAIT | MSG_TRUNC);
  if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
  d.truncated = static_cast<std::size_t>(n) > kMaxDatagram || (msg.msg_flags & MSG_TRUNC);
  d.size = std::min(static_cast<std::size_t>(n), kMaxDatagram);
  d.time = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts;
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      d.time = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      uint32_t drops;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      drops_ = drops;
    }
  }
  if (d.time == 0) d.time = wall_time();
  return 1;
}

bool UdpSockets::wait(double timeout) {
  pollfd p{rx_, POLLIN, 0};
  // ppoll: nanoseconds, not poll's milliseconds (the arbiter wakes at a transmission's end)
  timespec ts{};
  if (timeout > 0) {
    ts.tv_sec = static_cast<time_t>(timeout);
    ts.tv_nsec = static_cast<long>((timeout - static_cast<double>(ts.tv_sec)) * 1e9);
  }
  return ppoll(&p, 1, &ts, nullptr) > 0 && (p.revents & POLLIN);
}

// ------------------------------------------------------------------------------------ the bus

namespace {
BusSpec checked(const BusSpec& spec) {
  if (spec.kind != BusSpec::Kind::Udp) throw BusSpecError("UdpBus: bus spec " + spec.canonical() + " is not udp");
  if (const std::string p = private_network_problem(spec); !p.empty()) throw std::runtime_error(p);
  return spec;
}
}  // namespace

UdpBus::UdpBus(const BusSpec& spec, const BusOptions& options)
    : Bus(checked(spec)), sockets_(spec.group, spec.port, spec.send_port(), spec.ttl, options.receive_buffer) {}

uint64_t UdpBus::key(const CanFrame& f, double timestamp) {
  uint64_t h;
  std::memcpy(&h, &timestamp, 8);
  // FNV-1a over the timestamp's bits and the frame
  uint64_t k = 1469598103934665603ull;
  auto mix = [&k](uint64_t v) {
    for (int i = 0; i < 8; ++i) k = (k ^ ((v >> (8 * i)) & 0xFF)) * 1099511628211ull;
  };
  mix(h);
  mix((uint64_t{f.id} << 8) | (f.extended << 1) | f.remote | (uint64_t{f.dlc} << 40));
  for (int i = 0; i < (f.remote ? 0 : f.dlc); ++i) mix(f.data[i]);
  return k;
}

bool UdpBus::send(const CanFrame& frame) { return send_at(frame, wall_time()); }

bool UdpBus::send_at(const CanFrame& frame, double timestamp) {
  if (!valid_frame(frame)) {
    ++counters_.refused[static_cast<std::size_t>(Refuse::Invalid)];
    return false;
  }
  out_.clear();
  pack_datagram(frame, timestamp, out_);
  Refuse why{};
  if (!sockets_.send(out_.data(), out_.size(), why)) {
    ++counters_.refused[static_cast<std::size_t>(why)];
    return false;
  }
  ++counters_.sent;
  const uint64_t k = key(frame, timestamp);
  ++sent_[k];
  sent_order_.push_back(k);
  if (sent_order_.size() > kRememberSent) {
    const auto it = sent_.find(sent_order_.front());
    if (it != sent_.end() && --it->second == 0) sent_.erase(it);
    sent_order_.pop_front();
  }
  return true;
}

std::size_t UdpBus::receive(std::vector<Delivery>& out, std::size_t max) {
  std::size_t got = 0;
  UdpSockets::Datagram d;
  while (got < max && sockets_.read(d) > 0) {
    counters_.kernel_drops = sockets_.kernel_drops();
    if (d.truncated) {
      ++counters_.rejected[static_cast<std::size_t>(WireReject::Oversize)];
      continue;
    }
    const ParseResult r = parse_datagram(sockets_.buffer(), d.size);
    if (r.reject) {
      ++counters_.rejected[static_cast<std::size_t>(*r.reject)];
      continue;
    }
    if (const auto it = sent_.find(key(r.frame.frame, r.frame.timestamp)); it != sent_.end()) {
      ++counters_.own;  // stays remembered: the direct echo and the arbiter's copy both come back at most once each
      continue;
    }
    ++counters_.received;
    out.push_back(Delivery{r.frame.frame, d.time, r.frame.timestamp});
    ++got;
  }
  return got;
}

}  // namespace asv::legbus
