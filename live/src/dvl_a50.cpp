#include "viso/live/dvl_a50.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "viso/core/timing.h"

namespace viso::live {
namespace {

constexpr double kMaxSpeedMps = 20.0;

// A finite number field, or false.
bool number(const nlohmann::json& j, const char* key, double* out) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return false;
  *out = it->get<double>();
  return std::isfinite(*out);
}

// A time in microseconds (an integer, or a float holding one) to ns, or false.
bool micros(const nlohmann::json& j, const char* key, int64_t* out_ns) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return false;
  if (it->is_number_integer() || it->is_number_unsigned()) {
    if (it->is_number_unsigned() && it->get<uint64_t>() > static_cast<uint64_t>(INT64_MAX / 1000)) return false;
    const int64_t us = it->get<int64_t>();
    if (us < 0 || us > INT64_MAX / 1000) return false;
    *out_ns = us * 1000;
    return true;
  }
  const double us = it->get<double>();
  if (!(std::isfinite(us) && us >= 0.0 && us < 9e15)) return false;
  *out_ns = std::llround(us) * 1000;
  return true;
}

bool boolean(const nlohmann::json& j, const char* key, bool* out) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_boolean()) return false;
  *out = it->get<bool>();
  return true;
}

}  // namespace

DvlA50Params parse_dvl_endpoint(const std::string& text) {
  const std::string prefix = "tcp:";
  const std::string usage = "'" + text + "': expected tcp:HOST or tcp:HOST:PORT (the DVL A50's JSON port, 16171)";
  if (text.rfind(prefix, 0) != 0 || text.size() == prefix.size()) throw std::invalid_argument(usage);
  DvlA50Params p;
  const std::string rest = text.substr(prefix.size());
  const size_t colon = rest.rfind(':');
  p.host = rest.substr(0, colon);
  if (p.host.empty()) throw std::invalid_argument(usage);
  if (colon != std::string::npos) {
    const std::string port = rest.substr(colon + 1);
    char* end = nullptr;
    const long v = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || v <= 0 || v > 65535) throw std::invalid_argument(usage);
    p.port = static_cast<int>(v);
  }
  return p;
}

DvlA50Decoder::DvlA50Decoder(const DvlA50Params& params)
    : p_(params), clock_(params.offset_window_s, params.max_clock_step_s) {}

void DvlA50Decoder::bad(const std::string& why) {
  ++counts_.bad;
  if (first_bad_.empty()) first_bad_ = "line " + std::to_string(counts_.lines) + ": " + why;
}

void DvlA50Decoder::on_bytes(const char* data, std::size_t n, int64_t arrival,
                             const std::function<void(const DvlSample&)>& on_ping) {
  counts_.bytes += n;
  for (std::size_t i = 0; i < n; ++i) {
    const char c = data[i];
    if (c != '\n') {
      if (overlong_) continue;
      if (line_.size() >= p_.max_line_bytes) {
        overlong_ = true;
        line_.clear();
        continue;
      }
      line_.push_back(c);
      continue;
    }
    ++counts_.lines;
    if (overlong_) {
      bad("longer than " + std::to_string(p_.max_line_bytes) + " bytes");
      overlong_ = false;
      continue;
    }
    std::string_view line(line_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    DvlSample d;
    std::string why;
    if (!line.empty() && on_line(line, arrival, &d, &why) && on_ping) on_ping(d);
    line_.clear();
  }
}

bool DvlA50Decoder::on_line(std::string_view line, int64_t arrival, DvlSample* out, std::string* why) {
  why->clear();
  const nlohmann::json j = nlohmann::json::parse(line.begin(), line.end(), nullptr, false);
  auto fail = [&](const std::string& w) {
    *why = w;
    bad(w);
    return false;
  };
  if (j.is_discarded() || !j.is_object()) return fail("not a JSON object");
  const auto type = j.find("type");
  if (type == j.end() || !type->is_string()) return fail("no \"type\"");
  if (type->get_ref<const std::string&>() != "velocity") {
    ++counts_.other;
    return false;
  }
  DvlSample d;
  double v[3], fom = 0, altitude = 0;
  bool valid = false;
  int64_t tov_ns = 0, tot_ns = 0;
  if (!number(j, "vx", &v[0]) || !number(j, "vy", &v[1]) || !number(j, "vz", &v[2]) || !number(j, "fom", &fom) ||
      !number(j, "altitude", &altitude) || !boolean(j, "velocity_valid", &valid))
    return fail("a velocity report without finite vx, vy, vz, fom, altitude or a velocity_valid flag");
  if (!micros(j, "time_of_validity", &tov_ns)) return fail("no time_of_validity [us]");
  if (!micros(j, "time_of_transmission", &tot_ns)) tot_ns = tov_ns;
  const auto tr = j.find("transducers");
  if (tr == j.end() || !tr->is_array() || tr->size() != 4) return fail("\"transducers\" is not an array of 4");
  bool seen[4] = {false, false, false, false};
  int valid_beams = 0;
  for (const nlohmann::json& b : *tr) {
    double id = -1, vel = 0, dist = 0;
    bool bv = false;
    if (!b.is_object() || !number(b, "id", &id) || !number(b, "velocity", &vel) || !number(b, "distance", &dist) ||
        !boolean(b, "beam_valid", &bv))
      return fail("a transducer without a finite id, velocity, distance or a beam_valid flag");
    if (!(id == 0 || id == 1 || id == 2 || id == 3) || seen[static_cast<int>(id)])
      return fail("transducer id " + std::to_string(id) + " is not one of 0-3, once each");
    seen[static_cast<int>(id)] = true;
    if (!bv) continue;  // numbers 0
    if (dist < 0.0 || std::abs(vel) > kMaxSpeedMps) return fail("a valid beam with a negative distance or over 20 m/s");
    DvlBeam& beam = d.beams[static_cast<std::size_t>(id)];
    beam = {vel, dist, true};
    ++valid_beams;
  }
  d.v_D_mps = valid ? Vec3(v[0], v[1], v[2]) : Vec3::Zero();
  if (valid) {
    if (d.v_D_mps.norm() > kMaxSpeedMps) return fail("a velocity over 20 m/s");
    if (fom < 0.0 || altitude < 0.0) return fail("a valid velocity with a negative fom or altitude");
    if (valid_beams < 3) return fail("velocity_valid with " + std::to_string(valid_beams) + " valid beams");
  }
  d.valid = valid;
  d.fom_mps = valid ? fom : 0.0;
  d.altitude_m = valid ? altitude : 0.0;
  d.has_beams = true;
  // The DVL's processing delay (validity to transmission) is kept; only the transport is estimated.
  const int64_t tot_local = clock_.to_local(tot_ns, arrival);
  counts_.clock_jumps = clock_.jumps();
  d.t_ns = tov_ns + (tot_local - tot_ns);
  if (d.t_ns <= last_t_) return fail("time_of_validity does not advance");
  last_t_ = d.t_ns;
  ++counts_.pings;
  if (!valid) ++counts_.pings_invalid;
  *out = d;
  return true;
}

DvlA50Source::DvlA50Source(const DvlA50Params& params, std::function<void(const DvlSample&)> on_ping)
    : p_(params), on_ping_(std::move(on_ping)), decoder_(params) {
  thread_ = std::thread([this] { loop(); });
}

DvlA50Source::~DvlA50Source() { stop(); }

void DvlA50Source::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

DvlA50Counts DvlA50Source::counts() const {
  std::lock_guard<std::mutex> l(mutex_);
  return decoder_.counts();
}

std::string DvlA50Source::status() const {
  std::lock_guard<std::mutex> l(mutex_);
  std::string s = status_;
  if (!decoder_.first_bad().empty()) s += (s.empty() ? "" : "; ") + ("dropped " + decoder_.first_bad());
  return s;
}

void DvlA50Source::loop() {
  const std::string where = "dvl tcp:" + p_.host + ":" + std::to_string(p_.port);
  auto set_status = [&](const std::string& s) {
    std::lock_guard<std::mutex> l(mutex_);
    status_ = s.empty() ? s : where + ": " + s;
  };
  auto pause = [&] {  // reconnect_s, in steps that notice stop()
    for (double waited = 0.0; waited < p_.reconnect_s && !stop_; waited += 0.05)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  };
  std::vector<char> buf(4096);
  while (!stop_) {
    addrinfo hints{}, *res = nullptr;
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_STREAM;
    if (getaddrinfo(p_.host.c_str(), std::to_string(p_.port).c_str(), &hints, &res) != 0 || !res) {
      set_status("cannot resolve the host");
      pause();
      continue;
    }
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    bool connected = false, refused = false;
    if (fd >= 0) {
      // A non-blocking connect, waited for in steps that notice stop().
      fcntl(fd, F_SETFL, fcntl(fd, F_GETFL, 0) | O_NONBLOCK);
      if (connect(fd, res->ai_addr, res->ai_addrlen) == 0) {
        connected = true;
      } else if (errno == EINPROGRESS) {
        for (int step = 0; step < 40 && !stop_ && !connected; ++step) {
          pollfd pfd{fd, POLLOUT, 0};
          if (poll(&pfd, 1, 50) > 0) {
            int err = 0;
            socklen_t len = sizeof(err);
            getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
            if (err != 0) {
              set_status(std::string("cannot connect: ") + std::strerror(err));
              refused = true;
              break;
            }
            connected = true;
          }
        }
        if (!connected && !refused && !stop_) set_status("cannot connect: no answer in 2 s");
      } else {
        set_status(std::string("cannot connect: ") + std::strerror(errno));
      }
    }
    freeaddrinfo(res);
    if (!connected) {
      if (fd >= 0) close(fd);
      pause();
      continue;
    }
    {
      std::lock_guard<std::mutex> l(mutex_);
      status_.clear();
      decoder_.on_connect();
    }
    while (!stop_) {
      pollfd pfd{fd, POLLIN, 0};
      const int r = poll(&pfd, 1, 100);
      if (r == 0) continue;
      const ssize_t n = r > 0 ? recv(fd, buf.data(), buf.size(), 0) : -1;
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) {
        set_status(n == 0 ? "the DVL closed the connection" : std::string("receive failed: ") + std::strerror(errno));
        break;
      }
      const int64_t arrival = steady_now_ns();
      std::vector<DvlSample> pings;
      {
        std::lock_guard<std::mutex> l(mutex_);
        decoder_.on_bytes(buf.data(), static_cast<std::size_t>(n), arrival,
                          [&](const DvlSample& d) { pings.push_back(d); });
      }
      for (const DvlSample& d : pings) on_ping_(d);  // outside the lock: the runtime may take time
    }
    close(fd);
    if (!stop_) pause();
  }
}

}  // namespace viso::live
