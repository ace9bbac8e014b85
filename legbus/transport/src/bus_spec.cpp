// The bus spec parser (bus_spec.hpp, docs/legbus-transports.md "Bus specs").
#include "asv/legbus/bus_spec.hpp"

#include "asv/legbus/timing.hpp"

#include <arpa/inet.h>

#include <cctype>
#include <cmath>
#include <cstdlib>

namespace asv::legbus {
namespace {

[[noreturn]] void fail(const std::string& text, const std::string& what) {
  throw BusSpecError("bus spec \"" + text + "\": " + what + "; " + kAcceptedSpecs);
}

bool all_digits(const std::string& s) {
  if (s.empty() || s.size() > 5) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

uint16_t parse_port(const std::string& text, const std::string& s, const char* what) {
  if (!all_digits(s)) fail(text, std::string(what) + " \"" + s + "\" is not a number 1024..65535");
  const long n = std::strtol(s.c_str(), nullptr, 10);
  if (n < 1024 || n > 65535) fail(text, std::string(what) + " " + s + " is outside 1024..65535");
  return static_cast<uint16_t>(n);
}

void parse_group(const std::string& text, const std::string& g) {
  in_addr a{};
  if (g.find(':') != std::string::npos) fail(text, "GROUP \"" + g + "\": IPv6 groups are not supported");
  if (inet_pton(AF_INET, g.c_str(), &a) != 1) fail(text, "GROUP \"" + g + "\" is not a dotted IPv4 address");
  const uint32_t h = ntohl(a.s_addr);
  if ((h >> 28) != 0xE) fail(text, "GROUP " + g + " is not an IPv4 multicast address (224.0.0.0 .. 239.255.255.255)");
  if ((h >> 8) == 0xE00000) fail(text, "GROUP " + g + " is in 224.0.0.0/24, reserved for routing protocols");
}

}  // namespace

std::string BusSpec::canonical() const {
  switch (kind) {
    case Kind::Inproc:
      return "inproc";
    case Kind::SocketCan:
      return "socketcan:" + iface;
    case Kind::Udp: {
      std::string s = "udp:" + group + ":" + std::to_string(port);
      std::string opts;
      if (ttl != 0) opts += "ttl=" + std::to_string(ttl);
      if (arbiter_port) opts += std::string(opts.empty() ? "" : "&") + "arbiter=" + std::to_string(*arbiter_port);
      return opts.empty() ? s : s + "?" + opts;
    }
  }
  return "?";
}

BusSpec parse_bus_spec(const std::string& text) {
  BusSpec s;
  if (text.empty()) fail(text, "empty");
  for (char c : text)
    if (std::isspace(static_cast<unsigned char>(c)) || !std::isprint(static_cast<unsigned char>(c)))
      fail(text, "contains a space or control character");
  if (text == "inproc") return s;
  if (text.rfind("inproc", 0) == 0) fail(text, "inproc takes no address or options");
  if (text.rfind("socketcan", 0) == 0) {
    if (text.size() <= 10 || text[9] != ':') fail(text, "socketcan needs an interface: socketcan:IFACE (vcan0, can0)");
    s.kind = BusSpec::Kind::SocketCan;
    s.iface = text.substr(10);
    // IFNAMSIZ is 16 including the terminating NUL
    if (s.iface.size() > 15) fail(text, "IFACE \"" + s.iface + "\" is longer than 15 characters");
    for (char c : s.iface)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.')
        fail(text, "IFACE \"" + s.iface + "\" may hold only letters, digits, '_', '-' and '.'");
    return s;
  }
  if (text.rfind("udp", 0) != 0) {
    const auto colon = text.find(':');
    fail(text, "unknown kind \"" + text.substr(0, colon) + "\"");
  }
  s.kind = BusSpec::Kind::Udp;
  std::string rest = text.substr(3);
  std::string query;
  if (const auto q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
    if (query.empty()) fail(text, "'?' without options");
  }
  if (!rest.empty()) {
    if (rest[0] != ':') fail(text, "udp is followed by ':GROUP:PORT' or nothing");
    rest = rest.substr(1);
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos || colon == 0) fail(text, "udp: needs both GROUP and PORT (udp:GROUP:PORT)");
    s.group = rest.substr(0, colon);
    parse_group(text, s.group);
    s.port = parse_port(text, rest.substr(colon + 1), "PORT");
  }
  if (s.group == "239.74.163.2" || s.port == 43113)
    fail(text, "python-can's default group 239.74.163.2 / port 43113 is refused (other programs use it)");
  if (s.group == "239.255.76.67" && s.port == 7667) fail(text, "that is LCM's default group and port");
  bool seen_ttl = false, seen_arbiter = false;
  std::size_t pos = 0;
  while (!query.empty() && pos <= query.size()) {
    const auto amp = query.find('&', pos);
    const std::string opt = query.substr(pos, amp == std::string::npos ? std::string::npos : amp - pos);
    const auto eq = opt.find('=');
    const std::string key = opt.substr(0, eq), value = eq == std::string::npos ? "" : opt.substr(eq + 1);
    if (key == "ttl") {
      if (seen_ttl) fail(text, "option ttl given twice");
      seen_ttl = true;
      if (value != "0" && value != "1") fail(text, "ttl=" + value + ": accepted are ttl=0 (this host) and ttl=1");
      s.ttl = value[0] - '0';
    } else if (key == "arbiter") {
      if (seen_arbiter) fail(text, "option arbiter given twice");
      seen_arbiter = true;
      if (eq == std::string::npos) {
        if (s.port > 65535 - kArbiterPortOffset) fail(text, "PORT + 16 (the arbiter's default port) exceeds 65535");
        s.arbiter_port = static_cast<uint16_t>(s.port + kArbiterPortOffset);
      } else {
        s.arbiter_port = parse_port(text, value, "arbiter PORT");
      }
      if (*s.arbiter_port == s.port) fail(text, "the arbiter's port must differ from the bus port");
    } else {
      fail(text, "unknown option \"" + opt + "\" (options: ttl=0|1, arbiter[=PORT])");
    }
    if (amp == std::string::npos) break;
    pos = amp + 1;
  }
  return s;
}

double parse_bitrate(const std::string& text) {
  // the one number parser (the timing model's), with the transports' own range
  const std::string accepted = "accepted: 10k .. 1M bit/s, as 500k, 1M or 125000";
  double b = 0;
  std::string error;
  if (text.empty()) throw BusSpecError("bitrate \"\": empty; " + accepted);
  if (!timing::parse_bitrate(text, b, error) || b < 10e3)
    throw BusSpecError("bitrate \"" + text + "\": not a bitrate in 10k .. 1M; " + accepted);
  return b;
}

}  // namespace asv::legbus
