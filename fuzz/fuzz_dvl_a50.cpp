// The DVL A50 JSON decoder on arbitrary bytes, fed in pieces whose sizes come from the input
// itself; every ping it delivers must keep the dvl0 format's rules (advancing stamps, speeds under
// 20 m/s, invalid beams zero, a valid ping with 3 or more valid beams), and each line must be
// counted once as a ping, another report or a bad line.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "viso/live/dvl_a50.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  viso::live::DvlA50Params params;
  params.max_line_bytes = 2048;
  viso::live::DvlA50Decoder d(params);
  size_t at = 0;
  const size_t step = size > 0 ? 1 + data[0] % 97 : 1;
  int64_t arrival = 1'000'000'000, last_t = INT64_MIN;
  while (at < size) {
    const size_t n = std::min(step, size - at);
    arrival += 1'000'000 * static_cast<int64_t>(data[at] % 200);
    d.on_bytes(reinterpret_cast<const char*>(data + at), n, arrival, [&](const viso::DvlSample& s) {
      if (s.t_ns <= last_t) std::abort();
      last_t = s.t_ns;
      if (!s.v_D_mps.allFinite() || s.v_D_mps.norm() > 20.0 || !(s.fom_mps >= 0.0) || !(s.altitude_m >= 0.0))
        std::abort();
      int valid = 0;
      for (const viso::DvlBeam& b : s.beams) {
        if (!std::isfinite(b.velocity_mps) || !std::isfinite(b.distance_m) || b.distance_m < 0.0) std::abort();
        if (!b.valid && (b.velocity_mps != 0.0 || b.distance_m != 0.0)) std::abort();
        valid += b.valid;
      }
      if (s.valid && valid < 3) std::abort();
      if (!s.valid && !s.v_D_mps.isZero()) std::abort();
    });
    at += n;
  }
  const auto& c = d.counts();
  if (c.pings + c.other + c.bad > c.lines || c.bytes != size) std::abort();
  return 0;
}
