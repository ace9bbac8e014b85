// The arbiter (arbiter.hpp).
#include "asv/legbus/arbiter.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace asv::legbus {
namespace {
BusSpec checked(const BusSpec& spec) {
  if (spec.kind != BusSpec::Kind::Udp || !spec.arbiter_port)
    throw BusSpecError("the arbiter serves a udp bus with an input port: udp:GROUP:PORT?arbiter[=PORT], not \"" +
                       spec.canonical() + "\"");
  if (const std::string p = private_network_problem(spec); !p.empty()) throw std::runtime_error(p);
  return spec;
}

// A send-only socket to the mirror: GROUP:PORT at its ttl, no multicast loop.
int open_mirror(const BusSpec& m) {
  if (m.kind != BusSpec::Kind::Udp) throw BusSpecError("the mirror is a udp bus, not \"" + m.canonical() + "\"");
  if (const std::string p = private_network_problem(m); !p.empty()) throw std::runtime_error("mirror: " + p);
  auto fail = [&](const char* call, int fd) {
    const std::string e = std::string(call) + ": " + std::strerror(errno);
    if (fd >= 0) close(fd);
    throw std::runtime_error("mirror " + m.canonical() + ": " + e);
  };
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) fail("socket", fd);
  const unsigned char t = static_cast<unsigned char>(m.ttl), loop = 0;
  if (setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &t, sizeof t) != 0) fail("setsockopt(IP_MULTICAST_TTL)", fd);
  if (setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) fail("setsockopt(IP_MULTICAST_LOOP)", fd);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(m.port);
  if (inet_pton(AF_INET, m.group.c_str(), &a.sin_addr) != 1) fail("inet_pton", fd);
  if (connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) fail("connect", fd);
  return fd;
}
}  // namespace

Arbiter::Arbiter(const BusSpec& spec, const Options& options)
    : spec_(checked(spec)),
      options_(options),
      sockets_(spec.group, *spec.arbiter_port, spec.port, spec.ttl, options.receive_buffer) {
  if (!(options_.bitrate >= 1e3 && options_.bitrate <= 1e7))
    throw std::invalid_argument("arbiter: bitrate " + std::to_string(options_.bitrate) + " outside 1k .. 10M");
  prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);  // wake within ~1 us of a transmission's end, not the default 50 us
  if (options_.mirror) mirror_fd_ = open_mirror(*options_.mirror);
}

Arbiter::~Arbiter() {
  if (mirror_fd_ >= 0) close(mirror_fd_);
}

void Arbiter::release(const CanFrame& f) {
  const double now = wall_time();
  ++counters_.released;
  if (queue_.size() >= options_.queue_capacity) {
    ++counters_.dropped_full;
    return;
  }
  WireFrame w;
  w.frame = f;
  w.timestamp = now;
  queue_.emplace(std::make_pair(arbitration_key(f), seq_++), Waiting{w, now});
  counters_.max_queue = std::max(counters_.max_queue, queue_.size());
}

double Arbiter::frame_time(const CanFrame& f) const {
  return worst_case_frame_bits(f.remote ? 0 : f.dlc, f.extended) / options_.bitrate;
}

void Arbiter::take_input() {
  UdpSockets::Datagram d;
  while (sockets_.read(d) > 0) {
    counters_.kernel_drops = sockets_.kernel_drops();
    if (d.truncated) {
      ++counters_.rejected[static_cast<std::size_t>(WireReject::Oversize)];
      continue;
    }
    ParseResult r = parse_datagram(sockets_.buffer(), d.size);
    if (r.reject) {
      ++counters_.rejected[static_cast<std::size_t>(*r.reject)];
      continue;
    }
    ++counters_.arrived;
    if (queue_.size() >= options_.queue_capacity) {
      ++counters_.dropped_full;
    } else {
      queue_.emplace(std::make_pair(arbitration_key(r.frame.frame), seq_++), Waiting{r.frame, d.time});
      counters_.max_queue = std::max(counters_.max_queue, queue_.size());
    }
  }
}

void Arbiter::start_next() {
  if (transmitting_ || queue_.empty()) return;
  // the bus was free at busy_until_ or, idle since, at the first arrival; the winner is the lowest
  // key among the frames that had arrived by then (those arriving later wait for the next round)
  double first_arrival = INFINITY;
  for (const auto& [k, w] : queue_) first_arrival = std::min(first_arrival, w.arrival);
  const double start = std::max(busy_until_, first_arrival);
  auto it = queue_.begin();
  while (it != queue_.end() && it->second.arrival > start) ++it;
  current_ = it->second;
  queue_.erase(it);
  current_end_ = start + frame_time(current_.frame.frame);
  transmitting_ = true;
}

void Arbiter::emit_due() {
  if (!transmitting_) return;
  const double now = wall_time();
  if (now < current_end_) return;
  out_.clear();
  pack_datagram(current_.frame.frame, current_.frame.timestamp, out_);
  Refuse why{};
  if (sockets_.send(out_.data(), out_.size(), why))
    ++counters_.forwarded;
  else
    ++counters_.send_failed;
  if (mirror_fd_ >= 0) {
    if (::send(mirror_fd_, out_.data(), out_.size(), MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<ssize_t>(out_.size()))
      ++counters_.mirrored;
    else
      ++counters_.mirror_failed;
  }
  const double late = now - current_end_;
  counters_.max_late = std::max(counters_.max_late, late);
  counters_.sum_late += late;
  counters_.busy_time += frame_time(current_.frame.frame);
  busy_until_ = current_end_;
  transmitting_ = false;
  if (on_delivery_) on_delivery_(current_.frame.frame, current_end_);
}

void Arbiter::serve_once(double max_wait) {
  take_input();
  emit_due();
  take_input();  // what arrived during the transmission that just ended competes now
  start_next();
  emit_due();  // the bus was idle long enough: the frame is due already
  start_next();
  double wait = max_wait;
  if (transmitting_) wait = std::min(wait, std::max(0.0, current_end_ - wall_time()));
  if (timer_) wait = std::min(wait, std::max(0.0, timer_() - wall_time()));
  if (wait > 0) sockets_.wait(wait);
}

std::string Arbiter::counters_json() const {
  const Counters& c = counters_;
  std::string s = "{\"bus\":\"" + spec_.canonical() + "\",\"bitrate\":" + std::to_string(options_.bitrate) +
                  ",\"arrived\":" + std::to_string(c.arrived) + ",\"forwarded\":" + std::to_string(c.forwarded) +
                  ",\"dropped_full\":" + std::to_string(c.dropped_full) +
                  ",\"send_failed\":" + std::to_string(c.send_failed) + ",\"released\":" + std::to_string(c.released) +
                  ",\"mirrored\":" + std::to_string(c.mirrored) +
                  ",\"mirror_failed\":" + std::to_string(c.mirror_failed) +
                  ",\"kernel_drops\":" + std::to_string(c.kernel_drops) + ",\"rejected\":{";
  for (std::size_t i = 0; i < kWireRejectKinds; ++i)
    s += std::string(i ? "," : "") + "\"" + wire_reject_name(static_cast<WireReject>(i)) +
         "\":" + std::to_string(c.rejected[i]);
  char tail[256];
  std::snprintf(tail, sizeof tail, "},\"max_queue\":%zu,\"busy_time\":%.9g,\"max_late\":%.9g,\"mean_late\":%.9g}",
                c.max_queue, c.busy_time, c.max_late, c.forwarded ? c.sum_late / c.forwarded : 0.0);
  return s + tail;
}

}  // namespace asv::legbus
