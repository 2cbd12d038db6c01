// The autopilot's MAVLink as measurements: the real ArduSub log through the decoder (with its
// reception times) and replayed over a real loopback socket.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <thread>

#include "viso/live/mavlink_input.h"
#include "viso/live/mavlink_messages.h"
#include "viso/live/tlog.h"

using namespace viso;
using namespace viso::live;

namespace {
const std::string kTlog = std::string(VISO_TEST_DATA) + "/ardusub_small.tlog";

struct Got {
  std::vector<ImuSample> imu;
  std::vector<PressureSample> pressure;
};

Got decode(const std::string& imu_message, MavlinkInputDecoder** keep = nullptr) {
  static std::unique_ptr<MavlinkInputDecoder> dec;
  MavlinkInputParams p;
  p.imu_message = imu_message;
  p.min_imu_rate_hz = 100.0;
  dec = std::make_unique<MavlinkInputDecoder>(p);
  Got g;
  for (const TlogRecord& r : read_tlog(kTlog))
    dec->on_datagram(
        r.packet.data(), r.packet.size(), static_cast<int64_t>(r.t_us) * 1000,
        [&](const ImuSample& s) { g.imu.push_back(s); }, [&](const PressureSample& s) { g.pressure.push_back(s); });
  if (keep) *keep = dec.get();
  return g;
}
}  // namespace

TEST_CASE("autopilot input: the real log's IMU and pressure in SI units, its 2 Hz IMU refused", "[live][mavlink]") {
  MavlinkInputDecoder* dec = nullptr;
  MavlinkInputParams loose;
  {
    // RAW_IMU at its real rate (2 Hz in this log): refused after the rate window, with the
    // parameter to raise.
    const Got g = decode("RAW_IMU", &dec);
    INFO(dec->status());
    CHECK(dec->refused());
    CHECK(dec->status().find("SRn_RAW_SENS") != std::string::npos);
    CHECK(dec->counts().imu_rate_hz == Approx(2.0).margin(0.3));
    CHECK(g.imu.size() <= 6);  // the first rate window only
    CHECK(g.pressure.size() + dec->counts().pressure_out_of_order == 635);
    CHECK(g.pressure.size() > 600);
    for (const PressureSample& p : g.pressure) {
      CHECK(p.pressure_pa > 95000.0);  // Pa, at the surface
      CHECK(p.pressure_pa < 110000.0);
      CHECK(p.temperature_degc > 0.0);
      CHECK(p.temperature_degc < 40.0);
    }
    // Local times increase with the log's reception times.
    for (size_t i = 1; i < g.pressure.size(); ++i) CHECK(g.pressure[i].t_ns > g.pressure[i - 1].t_ns);
    CHECK(dec->counts().frames == 35912);    // the four bad checksums of the camera manager left out
    CHECK(dec->counts().other_systems > 0);  // the camera manager, the GCS
  }
  {
    const Got g = decode("SCALED_IMU2", &dec);
    CHECK(g.imu.empty());
    CHECK(dec->refused());
    CHECK(dec->status().find("all zeros") != std::string::npos);
  }
  {
    // With the rate check relaxed, every RAW_IMU sample: specific force up (+z in FLU), |a| = g.
    MavlinkInputParams p;
    p.imu_message = "RAW_IMU";
    p.min_imu_rate_hz = 1.0;
    MavlinkInputDecoder d(p);
    std::vector<ImuSample> imu;
    for (const TlogRecord& r : read_tlog(kTlog))
      d.on_datagram(
          r.packet.data(), r.packet.size(), static_cast<int64_t>(r.t_us) * 1000,
          [&](const ImuSample& s) { imu.push_back(s); }, nullptr);
    CHECK(!d.refused());
    CHECK(imu.size() + d.counts().imu_out_of_order == 528);
    CHECK(imu.size() > 500);
    for (const ImuSample& s : imu) {
      CHECK(s.accel_mps2.norm() == Approx(9.81).margin(1.0));
      CHECK(s.accel_mps2.z() > 8.0);
      CHECK(s.gyro_radps.norm() < 0.5);
    }
    for (size_t i = 1; i < imu.size(); ++i) CHECK(imu[i].t_ns > imu[i - 1].t_ns);
    CHECK(d.counts().clock_jumps == 0);
  }
  {
    // The autopilot reboots 100 s into the log: its boot-time stamps start over. The jump is
    // counted and the local stamps go on increasing after it.
    MavlinkInputParams p;
    p.imu_message = "RAW_IMU";
    p.min_imu_rate_hz = 1.0;
    MavlinkInputDecoder d(p);
    std::vector<ImuSample> imu;
    const auto log = read_tlog(kTlog);
    const uint64_t t_reboot = log.front().t_us + 100'000'000;
    for (const TlogRecord& r : log) {
      std::vector<uint8_t> pk = r.packet;
      const uint32_t id = pk[7] | pk[8] << 8 | pk[9] << 16;
      if (r.t_us > t_reboot && id == 27) {  // RAW_IMU re-stamped from a fresh boot, re-encoded
        mavlink::Frame f;
        f.msgid = 27;
        std::copy(pk.begin() + 10, pk.end() - 2, f.payload.begin());
        auto m = *mavlink::RawImu::unpack(f);
        m.time_usec = r.t_us - t_reboot;
        pk = mavlink::encode(m, pk[4], pk[5], pk[6]);
      } else if (r.t_us > t_reboot && id == 137) {  // and the pressure
        mavlink::Frame f;
        f.msgid = 137;
        std::copy(pk.begin() + 10, pk.end() - 2, f.payload.begin());
        auto m = *mavlink::ScaledPressure2::unpack(f);
        m.time_boot_ms = static_cast<uint32_t>((r.t_us - t_reboot) / 1000);
        pk = mavlink::encode(m, pk[4], pk[5], pk[6]);
      }
      d.on_datagram(
          pk.data(), pk.size(), static_cast<int64_t>(r.t_us) * 1000, [&](const ImuSample& s) { imu.push_back(s); },
          nullptr);
    }
    CHECK(d.counts().clock_jumps == 1);
    CHECK(imu.size() > 500);
    for (size_t i = 1; i < imu.size(); ++i) CHECK(imu[i].t_ns > imu[i - 1].t_ns);
  }
  CHECK_THROWS(MavlinkInputDecoder([] {
    MavlinkInputParams q;
    q.imu_message = "ATTITUDE";
    return q;
  }()));
}

TEST_CASE("autopilot input over a real UDP socket: the log replayed gives the same counts",
          "[live][mavlink][integration]") {
  MavlinkInputParams p;
  p.bind_ip = "127.0.0.1";
  p.port = 0;
  p.imu_message = "RAW_IMU";
  std::atomic<int> imu{0}, pressure{0};
  MavlinkInputSource src(
      p, [&](const ImuSample&) { ++imu; }, [&](const PressureSample&) { ++pressure; });
  UdpSender tx(UdpEndpoint{"127.0.0.1", src.port()});
  const auto log = read_tlog(kTlog);
  // Fast, but never more than 100 datagrams ahead of the receiver: a loaded machine that
  // deschedules its thread must not overflow the socket's buffer (a loss this test would count).
  for (size_t i = 0; i < log.size(); ++i) {
    REQUIRE(tx.send(log[i].packet));
    for (int k = 0; k < 2000 && i >= 100 && src.counts().datagrams < i - 100; ++k)
      std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  for (int k = 0; k < 200 && src.counts().datagrams < log.size(); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  src.stop();
  const MavlinkInputCounts c = src.counts();
  CHECK(c.datagrams == log.size());
  CHECK(c.frames == 35912);
  INFO("decoder counts: imu " << c.imu << ", zero " << c.imu_zero << ", pressure " << c.pressure << ", other "
                              << c.other_systems << ", jumps " << c.clock_jumps << "; status " << src.status());
  CHECK(pressure + c.pressure_out_of_order + c.imu_out_of_order + c.imu + c.imu_zero ==
        635 + 528);  // every one used or counted
  CHECK(pressure > 0);
  CHECK(c.imu > 0);  // replayed fast, the rate passes
  CHECK(imu == static_cast<int>(c.imu));
}
