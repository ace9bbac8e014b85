// Raw SocketCAN (socketcan_bus.hpp); the kernel's interface: Documentation/networking/can.rst.
#include "asv/legbus/socketcan_bus.hpp"

#include <stdexcept>

#ifdef ASV_LEGBUS_HAVE_SOCKETCAN
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#endif

namespace asv::legbus {

#ifndef ASV_LEGBUS_HAVE_SOCKETCAN

std::string socketcan_unavailable() {
  return "this build has no SocketCAN (<linux/can.h> was missing at compile time)";
}
std::unique_ptr<Bus> open_socketcan(const BusSpec& spec, const BusOptions&) {
  throw std::runtime_error("bus " + spec.canonical() + ": " + socketcan_unavailable());
}

#else

std::string socketcan_unavailable() {
  const int fd = socket(AF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0)
    return std::string("the kernel refuses socket(AF_CAN, SOCK_RAW, CAN_RAW): ") + std::strerror(errno) +
           " (no SocketCAN here: modprobe can-raw, or use a udp bus)";
  close(fd);
  return {};
}

can_frame to_kernel(const CanFrame& f) {
  can_frame k{};
  k.can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  if (f.remote) k.can_id |= CAN_RTR_FLAG;
  k.len = f.dlc;
  if (!f.remote) std::memcpy(k.data, f.data.data(), f.dlc);
  return k;
}

std::optional<WireReject> from_kernel(const can_frame& k, CanFrame& out) {
  if (k.can_id & CAN_ERR_FLAG) return WireReject::Unsupported;
  if (k.len > kMaxDataBytes) return WireReject::BadValue;
  out = CanFrame{};
  out.extended = (k.can_id & CAN_EFF_FLAG) != 0;
  out.remote = (k.can_id & CAN_RTR_FLAG) != 0;
  const uint32_t id = k.can_id & CAN_EFF_MASK;
  if (!out.extended && id > CAN_SFF_MASK) return WireReject::BadValue;
  out.id = id;
  out.dlc = k.len;
  if (!out.remote) std::memcpy(out.data.data(), k.data, k.len);
  return std::nullopt;
}

namespace {

class SocketCanBus final : public Bus {
 public:
  SocketCanBus(const BusSpec& spec, const BusOptions& options) : Bus(spec) {
    const std::string where = "bus " + spec.canonical() + ": ";
    if (const std::string why = socketcan_unavailable(); !why.empty()) throw std::runtime_error(where + why);
    fd_ = socket(AF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
    auto fail = [&](const std::string& what) {
      const std::string e = what + ": " + std::strerror(errno);
      close(fd_);
      throw std::runtime_error(where + e);
    };
    if (fd_ < 0) fail("socket");
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, spec.iface.c_str(), IFNAMSIZ - 1);
    if (ioctl(fd_, SIOCGIFINDEX, &ifr) != 0)
      fail("no CAN interface " + spec.iface + " (ip link add dev vcan0 type vcan)");
    const int one = 1;
    if (options.receive_buffer > 0)
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &options.receive_buffer, sizeof options.receive_buffer);
    setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
    setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) fail("bind");
  }
  ~SocketCanBus() override { close(fd_); }

  bool send(const CanFrame& f) override {
    if (!valid_frame(f)) return ++counters_.refused[static_cast<std::size_t>(Refuse::Invalid)], false;
    const can_frame k = to_kernel(f);
    if (write(fd_, &k, sizeof k) != static_cast<ssize_t>(sizeof k)) {
      const bool full = errno == EAGAIN || errno == ENOBUFS;
      ++counters_.refused[static_cast<std::size_t>(full ? Refuse::QueueFull : Refuse::Io)];
      return false;
    }
    ++counters_.sent;
    return true;
  }

  std::size_t receive(std::vector<Delivery>& out, std::size_t max) override {
    std::size_t got = 0;
    while (got < max) {
      can_frame k{};
      iovec iov{&k, sizeof k};
      alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
      msghdr msg{};
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof control;
      const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
      if (n < 0) break;
      double t = NAN;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) continue;
        if (c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts;
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          t = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
          uint32_t drops;
          std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
          counters_.kernel_drops = drops;
        }
      }
      if (n != static_cast<ssize_t>(sizeof k)) {  // a CAN FD frame (CANFD_MTU) or a short read
        ++counters_.rejected[static_cast<std::size_t>(WireReject::Unsupported)];
        continue;
      }
      Delivery d;
      if (const auto r = from_kernel(k, d.frame)) {
        ++counters_.rejected[static_cast<std::size_t>(*r)];
        continue;
      }
      d.time = t;
      d.sent_time = NAN;
      ++counters_.received;
      out.push_back(d);
      ++got;
    }
    return got;
  }

  bool wait(double timeout) override {
    pollfd p{fd_, POLLIN, 0};
    return poll(&p, 1, timeout <= 0 ? 0 : static_cast<int>(std::ceil(timeout * 1e3))) > 0;
  }
  int fd() const override { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace

std::unique_ptr<Bus> open_socketcan(const BusSpec& spec, const BusOptions& options) {
  return std::make_unique<SocketCanBus>(spec, options);
}

#endif

}  // namespace asv::legbus
