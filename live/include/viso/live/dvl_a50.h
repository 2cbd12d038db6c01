#pragma once
// The Water Linked DVL A50 over its TCP JSON API (docs/data_formats.md, "DVL A50 TCP JSON"): the
// DVL serves TCP port 16171 and sends one JSON object per line. Velocity reports (`"type":
// "velocity"`) become DVL pings: vx vy vz (v_D, the instrument frame: x forward, y right, z down),
// fom, altitude, velocity_valid, and per transducer (id 0-3, the beams of DATASET.md) velocity,
// distance and beam_valid; time_of_validity and time_of_transmission in microseconds of the DVL's
// clock. Other reports (dead reckoning, command responses) are counted and ignored.
//
// Every byte is untrusted: a line longer than `max_line_bytes` is dropped (up to its newline); a
// line that is not JSON, a velocity report missing a field or holding a non-finite number, a
// speed over 20 m/s, a negative fom or distance on valid data, velocity_valid with fewer than 3
// valid beams, a transducer id outside 0-3 or repeated, or a ping that does not advance in time
// is dropped and counted, with the first reason kept. An invalid beam's numbers are written as 0
// (the A50 reports -1 there), as the dvl0 format has it.
//
// Clock: the ping's stamp is time_of_validity (the middle of the ping) mapped to the local clock
// by the offset of time_of_transmission to the line's arrival (ClockOffset: the smallest over a
// window), so that the DVL's processing delay between the two is not mistaken for transport.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "viso/core/messages.h"
#include "viso/live/clock_offset.h"

namespace viso::live {

struct DvlA50Params {
  std::string host;  // the DVL's address (IPv4 or a name)
  int port = 16171;
  std::size_t max_line_bytes = 16384;  // a velocity report is under 1 kB
  double reconnect_s = 1.0;            // wait before connecting again after a failure or a close
  double offset_window_s = 10.0;
  double max_clock_step_s = 0.5;
};

// "tcp:HOST" or "tcp:HOST:PORT" (default port 16171). Throws std::invalid_argument saying what is
// wrong.
DvlA50Params parse_dvl_endpoint(const std::string& text);

struct DvlA50Counts {
  uint64_t bytes = 0, lines = 0;
  uint64_t pings = 0;          // velocity reports delivered (valid or not)
  uint64_t pings_invalid = 0;  // of them, without a velocity (no bottom lock)
  uint64_t other = 0;          // other report types
  uint64_t bad = 0;            // dropped lines (the reasons above)
  uint64_t clock_jumps = 0;
  uint64_t connects = 0;  // successful connections (more than 1: reconnections)
};

// Bytes to pings with the policies above (no socket: the tests and the fuzzer feed it directly).
class DvlA50Decoder {
 public:
  explicit DvlA50Decoder(const DvlA50Params& params);
  // Bytes received at arrival_local_ns (steady clock, ns): calls on_ping for each good velocity report.
  void on_bytes(const char* data, std::size_t n, int64_t arrival_local_ns,
                const std::function<void(const DvlSample&)>& on_ping);
  // One complete line (without its newline); "" in *why when it was good or not a velocity report.
  bool on_line(std::string_view line, int64_t arrival_local_ns, DvlSample* out, std::string* why);
  // A new connection: counted, and a partial line is not continued by the new stream.
  void on_connect() {
    line_.clear(), overlong_ = false;
    ++counts_.connects;
  }
  const DvlA50Counts& counts() const { return counts_; }
  const std::string& first_bad() const { return first_bad_; }  // the first dropped line's reason
  int64_t clock_offset_ns() const { return clock_.offset_ns(); }

 private:
  void bad(const std::string& why);
  DvlA50Params p_;
  std::string line_;
  bool overlong_ = false;  // dropping the rest of a line over the cap
  TimeNs last_t_ = -1;
  ClockOffset clock_;
  DvlA50Counts counts_;
  std::string first_bad_;
};

// The client thread: connects to the DVL, reads its reports, reconnects after reconnect_s when
// the connection fails or closes, until stop() (also on destruction).
class DvlA50Source {
 public:
  DvlA50Source(const DvlA50Params& params, std::function<void(const DvlSample&)> on_ping);
  ~DvlA50Source();
  DvlA50Source(const DvlA50Source&) = delete;
  DvlA50Source& operator=(const DvlA50Source&) = delete;
  DvlA50Counts counts() const;
  // The last connection problem ("" while connected), and the first dropped line's reason.
  std::string status() const;
  void stop();

 private:
  void loop();
  DvlA50Params p_;
  std::function<void(const DvlSample&)> on_ping_;
  mutable std::mutex mutex_;  // the decoder and the status, read while it runs
  DvlA50Decoder decoder_;
  std::string status_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace viso::live
