// The udp bus (legbus/transport/include/asv/legbus/udp_bus.hpp): refused on the host network, and
// inside a private network namespace (made here in a child process, as ./asv up does) frames
// between two endpoints, own frames counted apart, junk counted by reason.
#include <gtest/gtest.h>

#include <sched.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>

#include "asv/legbus/udp_bus.hpp"

using namespace asv::legbus;

namespace {

// Whether this process shares pid 1's network namespace (false when that cannot be read).
bool on_host_network() {
  struct stat self {
  }, init{};
  return stat("/proc/self/ns/net", &self) == 0 && stat("/proc/1/ns/net", &init) == 0 && self.st_ino == init.st_ino;
}

// The device of a default route that is not loopback (/proc/net/route), "" when there is none.
std::string default_route_device() {
  FILE* f = std::fopen("/proc/net/route", "r");
  if (!f) return "";
  char dev[64], dest[64];
  std::string out;
  char line[512];
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "%63s %63s", dev, dest) == 2 && std::string(dest) == "00000000" && std::string(dev) != "lo")
      out = dev;
  std::fclose(f);
  return out;
}

// Runs `body` in a child process inside a new network namespace with lo up and the multicast
// route via lo (tools/asvctl/netns.py does the same for ./asv up); returns the child's message
// ("" = passed), or why the namespace could not be made (then the test is skipped).
std::string in_private_namespace(const std::function<std::string()>& body, bool* skipped) {
  int fds[2];
  if (pipe(fds) != 0) return "pipe failed";
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::string msg;
    if (unshare(CLONE_NEWNET) != 0 && unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) {
      msg = std::string("SKIP unshare: ") + std::strerror(errno);
    } else if (std::system("ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo") !=
               0) {
      msg = "SKIP ip: could not set up lo in the new namespace";
    } else {
      try {
        msg = body();
      } catch (const std::exception& e) {
        msg = std::string("exception: ") + e.what();
      }
    }
    if (write(fds[1], msg.data(), msg.size()) < 0) _exit(3);
    _exit(0);
  }
  close(fds[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) return "the child died (signal " + std::to_string(WTERMSIG(status)) + ")";
  *skipped = out.rfind("SKIP", 0) == 0;
  return out;
}

CanFrame frame(uint32_t id, uint8_t dlc) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  for (int i = 0; i < dlc; ++i) f.data[i] = static_cast<uint8_t>(i * 17);
  return f;
}

#define CHECK(cond)                                                                   \
  do {                                                                                \
    if (!(cond)) return std::string("line ") + std::to_string(__LINE__) + ": " #cond; \
  } while (0)

}  // namespace

TEST(UdpBus, RefusedOnTheHostNetwork) {
  const std::string dev = default_route_device();
  if (!on_host_network() && dev.empty()) GTEST_SKIP() << "neither the host network nor a route off the machine here";
  const std::string p = private_network_problem(parse_bus_spec("udp"));
  EXPECT_NE(p.find("udp bus udp:239.255.65.86:47300: refused"), std::string::npos) << p;
  if (on_host_network())
    EXPECT_NE(p.find("refused on the host network"), std::string::npos) << p;
  else
    EXPECT_NE(p.find("leaves through " + dev), std::string::npos) << p;
  try {
    UdpBus bus(parse_bus_spec("udp"));
    ADD_FAILURE() << "a udp bus opened on the host network";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), p);
  }
}

TEST(UdpBus, ExchangesFramesInAPrivateNamespace) {
  bool skipped = false;
  const std::string r = in_private_namespace(
      [] {
        const BusSpec spec = parse_bus_spec("udp:239.255.65.90:47390");
        CHECK(private_network_problem(spec).empty());
        UdpBus a(spec), b(spec);
        CHECK(a.effective_receive_buffer() >= 1 << 20);
        for (int i = 0; i < 50; ++i) CHECK(a.send(frame(0x181, static_cast<uint8_t>(i % 9))));
        CHECK(b.send(frame(0x080, 0)));
        std::vector<Delivery> at_a, at_b;
        for (int k = 0; k < 100 && at_b.size() < 50; ++k)
          if (b.wait(0.05)) b.receive(at_b);
        for (int k = 0; k < 100 && at_a.size() < 1; ++k)
          if (a.wait(0.05)) a.receive(at_a);
        a.receive(at_a);
        CHECK(at_b.size() == 50);
        for (int i = 0; i < 50; ++i) {
          CHECK(at_b[i].frame == frame(0x181, static_cast<uint8_t>(i % 9)));
          CHECK(at_b[i].time >= at_b[i].sent_time);
          CHECK(at_b[i].time - at_b[i].sent_time < 1.0);
        }
        CHECK(at_a.size() == 1 && at_a[0].frame.id == 0x080);
        // each heard its own frames back through the multicast loop, and counted them apart
        b.receive(at_b);
        CHECK(a.counters().sent == 50 && a.counters().own == 50 && a.counters().received == 1);
        CHECK(b.counters().sent == 1 && b.counters().own == 1 && b.counters().received == 50);
        // junk from a plain socket: counted by reason, never delivered
        const int s = socket(AF_INET, SOCK_DGRAM, 0);
        sockaddr_in to{};
        to.sin_family = AF_INET;
        to.sin_port = htons(47390);
        inet_pton(AF_INET, "239.255.65.90", &to.sin_addr);
        const unsigned char ttl = 0;
        setsockopt(s, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, 1);
        const uint8_t junk[][3] = {{0xC1, 0, 0}, {0x93, 1, 2}, {0x81, 0x01, 0x02}};
        const std::size_t sizes[] = {1, 3, 3};  // malformed, truncated array (malformed), map with an int key
        for (int i = 0; i < 3; ++i) sendto(s, junk[i], sizes[i], 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
        std::vector<uint8_t> big(5000, 0xC0);
        sendto(s, big.data(), big.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
        close(s);
        std::vector<Delivery> none;
        for (int k = 0; k < 100 && b.counters().rejected_total() < 4; ++k)
          if (b.wait(0.05)) b.receive(none);
        CHECK(none.empty());
        CHECK(b.counters().rejected[static_cast<int>(WireReject::Malformed)] == 2);
        CHECK(b.counters().rejected[static_cast<int>(WireReject::BadKey)] == 1);
        CHECK(b.counters().rejected[static_cast<int>(WireReject::Oversize)] == 1);
        CHECK(b.counters().kernel_drops == 0);
        // another port is another bus
        UdpBus other(parse_bus_spec("udp:239.255.65.90:47391"));
        CHECK(a.send(frame(0x182, 1)));
        std::vector<Delivery> at_other;
        other.wait(0.1);
        other.receive(at_other);
        CHECK(at_other.empty());
        return std::string();
      },
      &skipped);
  if (skipped) GTEST_SKIP() << r;
  EXPECT_EQ(r, "");
}

TEST(UdpBus, KernelDropsAreCountedApart) {
  bool skipped = false;
  const std::string r = in_private_namespace(
      [] {
        const BusSpec spec = parse_bus_spec("udp:239.255.65.91:47392");
        BusOptions small;
        small.receive_buffer = 4096;  // a few datagrams
        UdpBus tx(spec), rx(spec, small);
        const int n = 2000;
        for (int i = 0; i < n; ++i)
          while (!tx.send(frame(0x181, 8))) tx.wait(0.001);
        std::vector<Delivery> got;
        while (rx.wait(0.05)) rx.receive(got);
        // the kernel reports the drops with the next datagram it queues (SO_RXQ_OVFL): one more
        CHECK(tx.send(frame(0x181, 8)));
        while (rx.wait(0.05)) rx.receive(got);
        const BusCounters& c = rx.counters();
        CHECK(c.kernel_drops > 0);
        CHECK(c.received + c.kernel_drops == static_cast<uint64_t>(n + 1));
        CHECK(c.rejected_total() == 0);
        return std::string();
      },
      &skipped);
  if (skipped) GTEST_SKIP() << r;
  EXPECT_EQ(r, "");
}
