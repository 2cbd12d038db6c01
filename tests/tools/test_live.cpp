// viso live on a short simulated SIO sequence replayed at 4x: the runtime drops nothing and
// then gives exactly viso run's trajectory; the IMU-rate poses computed in the IMU thread equal
// the filter's own prediction; the ODOMETRY stream arrives on a real loopback socket, every
// datagram checks, and its count and rate are the feed's.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "../common/process_temp_dir.h"
#include "viso/io/dataset.h"
#include "viso/live/camera_capture.h"
#include "viso/live/mavlink.h"
#include "viso/live/mavlink_messages.h"
#include "viso/live/udp.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/sonar/sonar_file.h"
#include "viso/tools/live_run.h"
#include "viso/tools/run.h"
#include "viso/tools/sequence_reader.h"

namespace {

std::string read_file(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// t -> x y z of a TUM file.
std::map<long long, std::array<double, 3>> positions(const std::string& p) {
  std::map<long long, std::array<double, 3>> out;
  std::ifstream f(p);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t, x, y, z;
    s >> t >> x >> y >> z;
    out[std::llround(t * 1e6)] = {x, y, z};
  }
  return out;
}

// An IMU sample (FLU body) as the autopilot sends it: HIGHRES_IMU in FRD, float.
viso::live::mavlink::HighresImu highres_imu(const viso::ImuSample& s, uint64_t time_usec) {
  viso::live::mavlink::HighresImu h;
  h.time_usec = time_usec;
  h.xacc = static_cast<float>(s.accel_mps2.x()), h.yacc = static_cast<float>(-s.accel_mps2.y());
  h.zacc = static_cast<float>(-s.accel_mps2.z());
  h.xgyro = static_cast<float>(s.gyro_radps.x()), h.ygyro = static_cast<float>(-s.gyro_radps.y());
  h.zgyro = static_cast<float>(-s.gyro_radps.z());
  return h;
}

// A 10 s simulated SIO sequence (no camera) in the test's folder `name`, and viso run on it;
// the run's options (sequence, outputs, config) for the live run to compare against.
viso::RunOptions simulate_and_run(const std::string& name, int seed, bool depth = false) {
  const auto dir = viso_test::process_temp_dir() / name;
  std::filesystem::remove_all(dir);
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 10.0;
  c.seed = seed;
  c.camera.enabled = false;
  c.depth.enabled = depth;
  viso::sim::simulate_sequence(c, (dir / "seq").string());
  viso::RunOptions ro;
  ro.sequence = (dir / "seq").string();
  ro.out_dir = (dir / "run").string();
  ro.config.run.use_depth = depth;
  ro.config.run.mode = "sio";
  ro.config.run.build_map = false;
  ro.write_map = false;
  ro.plots = false;
  viso::run_sequence(ro);
  return ro;
}

}  // namespace

TEST_CASE("viso live at 4x: nothing dropped, viso run's trajectory, ODOMETRY on a loopback socket",
          "[live][integration]") {
  const viso::RunOptions ro = simulate_and_run("live_sio", 5);
  const std::filesystem::path dir = std::filesystem::path(ro.sequence).parent_path();

  viso::live::UdpReceiver rx("127.0.0.1", 0, 2048);
  viso::live::mavlink::Parser parser;
  uint64_t odometry = 0, heartbeats = 0, datagrams = 0;
  std::atomic<bool> stop{false};
  std::thread listener([&] {
    viso::live::UdpDatagram d;
    while (!stop)
      if (rx.receive(&d, 50)) {
        ++datagrams;
        parser.feed(d.data.data(), d.data.size(), [&](const viso::live::mavlink::Frame& f) {
          odometry += f.msgid == viso::live::mavlink::Odometry::kId;
          heartbeats += f.msgid == viso::live::mavlink::Heartbeat::kId;
        });
      }
  });
  viso::LiveOptions lo;
  lo.replay = ro.sequence;
  lo.out_dir = (dir / "live").string();
  lo.speed = 4.0;
  lo.config = ro.config;
  // Generous limits: this test is about the merge's order, not about a loaded machine's speed.
  lo.config.live.max_wait_ms = 500.0;
  lo.config.live.max_lag_ms = 2000.0;
  lo.mavlink_out = viso::live::UdpEndpoint{"127.0.0.1", rx.port()};
  lo.record_dir = (dir / "recorded").string();
  const viso::LiveResult r = viso::run_live(lo, nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  stop = true;
  listener.join();

  const auto& k = r.counts;
  INFO("frames/scans dropped " << k.scans_dropped_lag << " " << k.scans_dropped_queue << " " << k.scans_dropped_late
                               << ", imu late " << k.imu_late);
  CHECK(k.imu_in == k.imu_fed);
  CHECK(k.scans_in == k.scans_fed);
  CHECK(k.imu_late == 0);
  CHECK(!r.stalled);
  REQUIRE(k.scans_fed > 40);
  // Nothing dropped: the estimator saw what viso run saw, in the same order.
  CHECK(read_file(lo.out_dir + "/trajectory.txt") == read_file(ro.out_dir + "/trajectory.txt"));
  // The IMU thread's poses against the filter's own IMU-rate prediction, at the same stamps.
  const auto fast = positions(lo.out_dir + "/trajectory_imu.txt");
  const auto filt = positions(ro.out_dir + "/trajectory_imu.txt");
  // They are the same computation from the same state, except for the samples that arrived
  // while a scan's update was in progress: those come from the state before it (the fast path
  // does not wait), and differ by that update's correction.
  size_t common = 0, same = 0;
  double worst = 0;
  for (const auto& [t, p] : fast) {
    const auto it = filt.find(t);
    if (it == filt.end()) continue;
    ++common;
    double d = 0;
    for (int i = 0; i < 3; ++i) d = std::max(d, std::abs(p[i] - it->second[i]));
    same += d < 1e-9;
    worst = std::max(worst, d);
  }
  INFO(common << " common stamps of " << fast.size() << ", " << same << " identical, largest difference " << worst
              << " m");
  CHECK(common > 0.95 * fast.size());
  CHECK(same > 0.25 * common);  // about 70 % here; the rest depends on the CPU's speed
  CHECK(worst < 0.03);
  // The stream: every datagram one good frame, the counts the feed's, about 30 Hz of wall time.
  CHECK(parser.stats().crc_errors == 0);
  CHECK(odometry == r.odometry_sent);
  CHECK(datagrams == odometry + heartbeats);
  CHECK(heartbeats >= 2);
  CHECK(r.odometry_rate_hz == Approx(30.0).epsilon(0.1));
  // --record: everything received, and viso run on the recording gives viso run's trajectory.
  CHECK(r.recorded.imu == k.imu_in);
  CHECK(r.recorded.scans == k.scans_in);
  CHECK(r.recorded.scans_dropped == 0);
  viso::RunOptions again = ro;
  again.sequence = lo.record_dir;
  again.out_dir = (dir / "run_recorded").string();
  viso::run_sequence(again);
  CHECK(read_file(again.out_dir + "/trajectory.txt") == read_file(ro.out_dir + "/trajectory.txt"));
}

TEST_CASE("viso live on live sensors: the autopilot's IMU over MAVLink and the sonar over UDP, SIO",
          "[live][integration]") {
  const viso::RunOptions ro = simulate_and_run("live_sensors", 6);
  const std::filesystem::path dir = std::filesystem::path(ro.sequence).parent_path();

  // Two free loopback ports for the live sources.
  int imu_port = 0, sonar_port = 0;
  {
    viso::live::UdpReceiver a("127.0.0.1", 0), b("127.0.0.1", 0);
    imu_port = a.port(), sonar_port = b.port();
  }
  viso::LiveOptions lo;
  lo.mavlink_in = viso::live::UdpEndpoint{"127.0.0.1", imu_port};
  lo.sonar_in = viso::live::UdpEndpoint{"127.0.0.1", sonar_port};
  lo.rig = ro.sequence;
  lo.out_dir = (dir / "live").string();
  lo.config = ro.config;
  std::atomic<bool> sent_all{false};
  lo.stop_requested = [&] { return sent_all.load(); };
  viso::live::UdpReceiver autopilot("127.0.0.1", 0, 2048);  // where ODOMETRY goes
  lo.mavlink_out = viso::live::UdpEndpoint{"127.0.0.1", autopilot.port()};
  std::atomic<uint64_t> odometry_seen{0};
  std::thread ap([&] {
    viso::live::mavlink::Parser p;
    viso::live::UdpDatagram d;
    while (!sent_all)
      if (autopilot.receive(&d, 50))
        p.feed(d.data.data(), d.data.size(), [&](const viso::live::mavlink::Frame& f) {
          odometry_seen += f.msgid == viso::live::mavlink::Odometry::kId;
        });
  });
  viso::LiveResult r;
  std::thread live([&] { r = viso::run_live(lo, nullptr); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the sockets open
  // The sonar's socket flooded with garbage at ten times its packet rate (50 datagrams a second).
  std::thread flood([&] {
    viso::live::UdpSender junk({"127.0.0.1", sonar_port});
    std::mt19937 rng(8);
    while (!sent_all) {
      std::vector<uint8_t> b(64 + rng() % 8000);
      for (auto& x : b) x = static_cast<uint8_t>(rng());
      if (rng() % 4 == 0) b[0] = 'R', b[1] = 'I', b[2] = 'P', b[3] = '2';  // some look like packets
      junk.send(b);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });

  // The vehicle: the sequence's IMU as HIGHRES_IMU (FRD) and its scans as RIP2 range images,
  // each sent when the wall clock reaches its time. Halfway (5 s in), the autopilot's clock jumps
  // 20 s ahead and the sonar restarts: its sequence ids start over and its clock is an hour on.
  viso::DatasetReaderOptions o = viso::sequence_reader_options();
  o.use_cameras = false;
  viso::DatasetReader reader(ro.sequence, o);
  const viso::SonarGeometry g = reader.rig().sonar0->sonar.value_or(viso::SonarGeometry{});
  viso::live::UdpSender to_imu({"127.0.0.1", imu_port}), to_sonar({"127.0.0.1", sonar_port});
  viso::Measurement m;
  long long t0 = -1, imu_sent = 0, scans_sent = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  uint8_t seq = 0;
  long long restart_at = -1;
  while (reader.next(&m)) {
    const long long t = viso::timestamp_of(m);
    if (t0 < 0) t0 = t;
    std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(t - t0));
    const bool second_half = t - t0 >= 5'000'000'000LL;
    if (const auto* s = std::get_if<viso::ImuSample>(&m)) {
      const uint64_t time_usec = static_cast<uint64_t>(t / 1000) + (second_half ? 20'000'000ULL : 0ULL);
      REQUIRE(to_imu.send(viso::live::mavlink::encode(highres_imu(*s, time_usec), seq++, 1, 1)));
      ++imu_sent;
    } else if (const auto* scan = std::get_if<viso::SonarScan>(&m)) {
      viso::sonar::RangeImageData im = viso::sonar::range_image_from_points(
          scan->points_So_m, g.width, g.height, g.fov_horizontal_deg, g.fov_vertical_deg, g.range_max_m);
      if (second_half && restart_at < 0) restart_at = scans_sent;
      im.t_ns = t + (second_half ? 3'600'000'000'000LL : 0LL);
      im.sequence_id = static_cast<uint32_t>(second_half ? scans_sent - restart_at : 100 + scans_sent);
      const std::string pk = viso::sonar::encode_range_image_packet(im);
      REQUIRE(to_sonar.send(reinterpret_cast<const uint8_t*>(pk.data()), pk.size()));
      ++scans_sent;
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  sent_all = true;
  live.join();
  flood.join();
  ap.join();

  INFO(r.init_status);
  for (const auto& w : r.warnings) INFO(w);
  CHECK(r.counts.imu_in >= static_cast<uint64_t>(0.99 * imu_sent));
  CHECK(r.counts.scans_fed >= static_cast<uint64_t>(0.95 * scans_sent));
  REQUIRE(r.init_status.rfind("initialised", 0) == 0);
  // The restart and both clock jumps were seen and counted.
  bool sonar_counted = false, imu_counted = false;
  for (const auto& w : r.warnings) {
    sonar_counted |= w.find("sonar-in:") == 0 && w.find(" 1 restarts, 1 clock jumps") != std::string::npos;
    imu_counted |= w.find("mavlink-in:") == 0 && w.find(" 1 clock jumps") != std::string::npos;
  }
  CHECK(sonar_counted);
  CHECK(imu_counted);
  // The flood was counted and left the feed's rate alone.
  bool counted = false;
  for (const auto& w : r.warnings) counted |= w.find("sonar-in:") == 0 && w.find(" 0 bad") == std::string::npos;
  CHECK(counted);
  CHECK(r.odometry_rate_hz == Approx(30.0).epsilon(0.1));
  CHECK(odometry_seen >= r.odometry_sent - 2);
  // The same estimate as the offline run, up to the transport (float IMU, 1 mm ranges) and
  // the local clock: pair the poses in order and compare.
  const auto live_p = positions(lo.out_dir + "/trajectory.txt");
  const auto off_p = positions(ro.out_dir + "/trajectory.txt");
  REQUIRE(live_p.size() > 30);
  std::vector<double> d;
  auto a = live_p.begin();
  auto b = off_p.begin();
  // Align the starts: the live run initialises at its own first still second.
  while (b != off_p.end() && a != live_p.end() && std::abs(b->second[0] - a->second[0]) > 0.01) ++b;
  for (; a != live_p.end() && b != off_p.end(); ++a, ++b)
    d.push_back(std::hypot(a->second[0] - b->second[0], a->second[1] - b->second[1], a->second[2] - b->second[2]));
  std::sort(d.begin(), d.end());
  INFO(d.size() << " pairs, median " << d[d.size() / 2] << " m, max " << d.back() << " m");
  CHECK(d.size() > 0.9 * off_p.size());
  CHECK(d[d.size() / 2] < 0.01);
  CHECK(d.back() < 0.05);
}

TEST_CASE("viso live through a 0.5 s IMU gap: reported, the estimate goes on", "[live][integration]") {
  const viso::RunOptions ro = simulate_and_run("live_gap", 7);
  const std::filesystem::path dir = std::filesystem::path(ro.sequence).parent_path();
  // Cut 0.5 s of IMU rows, 5 s in.
  const std::string csv = ro.sequence + "/mav0/imu0/data.csv";
  std::ifstream in(csv);
  std::string line, kept;
  long long t0 = -1;
  int cut = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') {
      kept += line + "\n";
      continue;
    }
    const long long t = std::stoll(line.substr(0, line.find(',')));
    if (t0 < 0) t0 = t;
    if (t - t0 >= 5'000'000'000LL && t - t0 < 5'500'000'000LL) {
      ++cut;
      continue;
    }
    kept += line + "\n";
  }
  in.close();
  std::ofstream(csv) << kept;
  REQUIRE(cut == 100);

  viso::LiveOptions lo;
  lo.replay = ro.sequence;
  lo.out_dir = (dir / "live").string();
  lo.speed = 4.0;
  lo.config = ro.config;
  const viso::LiveResult r = viso::run_live(lo, nullptr);
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  INFO(all);
  CHECK(all.find("gap") != std::string::npos);  // the reader's DataGap
  CHECK(!r.stalled);
  CHECK(r.counts.imu_late == 0);
  // Poses after the gap, and the last one near the offline run's (which had the IMU).
  const auto live_p = positions(lo.out_dir + "/trajectory.txt");
  const auto off_p = positions(ro.out_dir + "/trajectory.txt");
  REQUIRE(!live_p.empty());
  CHECK(live_p.rbegin()->first > t0 / 1000 + 9'000'000);
  const auto& a = live_p.rbegin()->second;
  const auto& b = off_p.rbegin()->second;
  const double d = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  INFO("last pose " << d << " m from the offline run's");
  CHECK(d < 0.1);
}

TEST_CASE("viso live VIO on a live camera: a side-by-side video file through VideoCapture, the IMU over MAVLink",
          "[live][integration]") {
  const auto dir = viso_test::process_temp_dir() / "live_camera";
  std::filesystem::remove_all(dir);
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 8.0;
  c.seed = 4;
  c.sonar.enabled = false;
  const std::string seq = (dir / "seq").string();
  viso::sim::simulate_sequence(c, seq);
  const std::string video = (dir / "stereo.mkv").string();
  REQUIRE(viso::live::write_side_by_side_video(seq, video, false) == 160);
  viso::RunOptions ro;
  ro.sequence = seq;
  ro.out_dir = (dir / "run").string();
  ro.config.run.mode = "vio";
  ro.config.run.build_map = false;
  ro.write_map = false;
  ro.plots = false;
  viso::run_sequence(ro);

  int imu_port = 0;
  {
    viso::live::UdpReceiver a("127.0.0.1", 0);
    imu_port = a.port();
  }
  viso::LiveOptions lo;
  lo.mavlink_in = viso::live::UdpEndpoint{"127.0.0.1", imu_port};
  lo.camera = video;
  lo.camera_side_by_side = true;
  lo.camera_file_start_s = c.camera.start_offset_s;  // the simulator's first frame after its first IMU sample
  lo.rig = seq;
  lo.out_dir = (dir / "live").string();
  lo.config = ro.config;
  std::atomic<bool> sent_all{false};
  lo.stop_requested = [&] { return sent_all.load(); };
  viso::LiveResult r;
  std::thread live([&] { r = viso::run_live(lo, nullptr); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the socket opens

  viso::DatasetReaderOptions o = viso::sequence_reader_options();
  o.use_cameras = false;
  viso::DatasetReader reader(seq, o);
  viso::live::UdpSender to_imu({"127.0.0.1", imu_port});
  viso::Measurement m;
  long long t0 = -1;
  const auto wall0 = std::chrono::steady_clock::now();
  uint8_t n = 0;
  while (reader.next(&m)) {
    const auto* s = std::get_if<viso::ImuSample>(&m);
    if (!s) continue;
    if (t0 < 0) t0 = s->t_ns;
    std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(s->t_ns - t0));
    REQUIRE(
        to_imu.send(viso::live::mavlink::encode(highres_imu(*s, static_cast<uint64_t>(s->t_ns / 1000)), n++, 1, 1)));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  sent_all = true;
  live.join();

  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  INFO(r.init_status << "\n" << all);
  REQUIRE(r.init_status.rfind("initialised", 0) == 0);
  CHECK(r.counts.frames_in >= 155);
  CHECK(r.counts.frames_fed >= 150);
  CHECK(all.find("sensor_silent") == std::string::npos);
  // The offline run's estimate, up to the transport: float IMU, and frames stamped on arrival.
  const auto live_p = positions(lo.out_dir + "/trajectory.txt");
  const auto off_p = positions(ro.out_dir + "/trajectory.txt");
  REQUIRE(live_p.size() > 100);
  auto a = live_p.begin();
  auto b = off_p.begin();
  std::vector<double> d;
  for (; a != live_p.end() && b != off_p.end(); ++a, ++b)
    d.push_back(std::hypot(a->second[0] - b->second[0], a->second[1] - b->second[1], a->second[2] - b->second[2]));
  std::sort(d.begin(), d.end());
  INFO(d.size() << " pairs of " << off_p.size() << ", median " << d[d.size() / 2] << " m, max " << d.back() << " m");
  CHECK(d.size() > 0.95 * off_p.size());
  CHECK(d[d.size() / 2] < 0.003);  // 0.15 mm here
  CHECK(d.back() < 0.02);          // 1.6 mm here
}

TEST_CASE("viso live VISO while the camera stops for 5 s: an event, the feed's quality and covariance show it",
          "[live][integration]") {
  const auto dir = viso_test::process_temp_dir() / "live_camera_stops";
  std::filesystem::remove_all(dir);
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 14.0;
  c.seed = 9;
  const std::string seq = (dir / "seq").string();
  viso::sim::simulate_sequence(c, seq);
  // No frames from 5 s to 10 s: both cameras' rows cut (their image files stay, unlisted).
  long long t0 = -1;
  {
    std::ifstream imu(seq + "/mav0/imu0/data.csv");
    std::string line;
    std::getline(imu, line);
    std::getline(imu, line);
    t0 = std::stoll(line.substr(0, line.find(',')));
  }
  const long long cut_from = t0 + 5'000'000'000LL, cut_to = t0 + 10'000'000'000LL;
  int cut = 0;
  for (const char* cam : {"cam0", "cam1"}) {
    const std::string csv = seq + "/mav0/" + cam + "/data.csv";
    std::ifstream in(csv);
    std::string line, kept;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] != '#') {
        const long long t = std::stoll(line.substr(0, line.find(',')));
        if (t >= cut_from && t < cut_to) {
          ++cut;
          continue;
        }
      }
      kept += line + "\n";
    }
    in.close();
    std::ofstream(csv) << kept;
  }
  REQUIRE(cut == 200);

  viso::live::UdpReceiver rx("127.0.0.1", 0, 2048);
  std::vector<viso::live::mavlink::Odometry> got;
  std::atomic<bool> stop{false};
  std::thread listener([&] {
    viso::live::mavlink::Parser parser;
    viso::live::UdpDatagram d;
    while (!stop)
      if (rx.receive(&d, 50))
        parser.feed(d.data.data(), d.data.size(), [&](const viso::live::mavlink::Frame& f) {
          if (auto o = viso::live::mavlink::Odometry::unpack(f)) got.push_back(*o);
        });
  });
  viso::LiveOptions lo;
  lo.replay = seq;
  lo.out_dir = (dir / "live").string();
  lo.speed = 2.0;
  lo.config.run.mode = "viso";
  lo.config.run.build_map = false;
  lo.mavlink_out = viso::live::UdpEndpoint{"127.0.0.1", rx.port()};
  const viso::LiveResult r = viso::run_live(lo, nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  stop = true;
  listener.join();

  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  INFO(r.init_status << "\n" << all);
  REQUIRE(r.init_status.rfind("initialised", 0) == 0);
  // The runtime's events: silent about a second (source_timeout_ms) into the gap, then resumed.
  CHECK(all.find("stereo silent") != std::string::npos);
  CHECK(all.find("stereo delivers again after 5.") != std::string::npos);
  // IMU and sonar went on: every IMU sample fed, scans fed through the gap.
  CHECK(r.counts.imu_fed == r.counts.imu_in);
  CHECK(r.counts.scans_fed >= r.counts.scans_in - 2);
  // The feed: quality 100 before, 50 during (the camera's -50; the sonar tracks), 100 after; the
  // position's variance (unobservable: it only grows) grows faster through the gap than after it.
  auto at = [&](double s) {
    const uint64_t us = static_cast<uint64_t>(t0 / 1000) + static_cast<uint64_t>(s * 1e6);
    const viso::live::mavlink::Odometry* best = nullptr;
    for (const auto& o : got)
      if (o.time_usec <= us) best = &o;
    REQUIRE(best != nullptr);
    return *best;
  };
  auto pos_var = [](const viso::live::mavlink::Odometry& o) {
    return o.pose_covariance[0] + o.pose_covariance[6] + o.pose_covariance[11];
  };
  const auto before = at(4.9), during = at(9.9), after = at(13.9);
  INFO("quality " << int(before.quality) << " " << int(during.quality) << " " << int(after.quality)
                  << "; position variance " << pos_var(before) << " " << pos_var(during) << " " << pos_var(after)
                  << " m^2; " << got.size() << " ODOMETRY");
  CHECK(before.quality == 100);
  CHECK(during.quality == 50);
  CHECK(after.quality == 100);
  const double growth_gap = (pos_var(during) - pos_var(before)) / 5.0;
  const double growth_after = (pos_var(after) - pos_var(during)) / 4.0;
  CHECK(pos_var(during) > 2.0 * pos_var(before));
  CHECK(growth_gap > 3.0 * growth_after);  // 6x here
  // The pose feed kept its rate through the gap: 30 Hz of wall time at 2x, 15 per sensor second.
  int in_gap = 0;
  for (const auto& o : got)
    in_gap +=
        o.time_usec >= static_cast<uint64_t>(cut_from / 1000) && o.time_usec < static_cast<uint64_t>(cut_to / 1000);
  CHECK(in_gap > 0.9 * 5.0 * 15.0);
}

TEST_CASE("viso live with the depth sensor: its samples merged in order, viso run's trajectory, recorded",
          "[live][depth][integration]") {
  const viso::RunOptions ro = simulate_and_run("live_sio_depth", 6, true);
  const std::filesystem::path dir = std::filesystem::path(ro.sequence).parent_path();
  viso::LiveOptions lo;
  lo.replay = ro.sequence;
  lo.out_dir = (dir / "live").string();
  lo.speed = 4.0;
  lo.config = ro.config;
  lo.config.live.max_wait_ms = 500.0;
  lo.config.live.max_lag_ms = 2000.0;
  lo.record_dir = (dir / "recorded").string();
  const viso::LiveResult r = viso::run_live(lo, nullptr);
  const auto& k = r.counts;
  INFO("pressure in " << k.pressure_in << ", fed " << k.pressure_fed << ", dropped " << k.pressure_dropped);
  CHECK(k.pressure_in == 500);
  CHECK(k.pressure_fed == k.pressure_in);
  CHECK(k.pressure_dropped == 0);
  // The depth samples between the IMU's, never waited for, reach the System in viso run's order.
  CHECK(read_file(lo.out_dir + "/trajectory.txt") == read_file(ro.out_dir + "/trajectory.txt"));
  const nlohmann::json run = nlohmann::json::parse(read_file(ro.out_dir + "/report.json"));
  CHECK(run["counts"]["depth_updates"].get<long long>() > 400);
  // The recording holds them as depth0 rows, with the rig's sensor.yaml beside them.
  viso::DatasetReaderOptions o;
  o.use_depth = true;
  viso::DatasetReader rec(lo.record_dir, o);
  REQUIRE(rec.has_depth());
  long long n = 0;
  viso::Measurement m;
  while (rec.next(&m)) n += std::holds_alternative<viso::PressureSample>(m);
  CHECK(n == 500);
}

namespace {

// The DVL's side of a TCP connection: a listening loopback socket and the one client it accepts.
class DvlServer {
 public:
  DvlServer() {
    srv_ = ::socket(AF_INET, SOCK_STREAM, 0);
    const int one = 1;
    ::setsockopt(srv_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = srv_ >= 0 && ::bind(srv_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 && ::listen(srv_, 1) == 0;
    socklen_t len = sizeof(a);
    ::getsockname(srv_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~DvlServer() {
    if (client_ >= 0) ::close(client_);
    if (srv_ >= 0) ::close(srv_);
  }
  bool ok() const { return ok_; }
  int port() const { return port_; }
  bool accept_client(int timeout_ms) {
    pollfd p{srv_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return false;
    client_ = ::accept(srv_, nullptr, nullptr);
    return client_ >= 0;
  }
  bool send_line(const std::string& s) {
    const std::string l = s + "\n";
    return ::send(client_, l.data(), l.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(l.size());
  }

 private:
  int srv_ = -1, client_ = -1, port_ = 0;
  bool ok_ = false;
};

// A ping as the A50 reports it (json_v3.1 velocity report), on the DVL's own clock [us].
std::string a50_report(const viso::DvlSample& d, long long tov_us, long long tot_us) {
  nlohmann::json j;
  j["time"] = 100.0;
  j["vx"] = d.v_D_mps.x(), j["vy"] = d.v_D_mps.y(), j["vz"] = d.v_D_mps.z();
  j["fom"] = d.fom_mps;
  j["covariance"] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  j["altitude"] = d.valid ? d.altitude_m : -1.0;
  for (int i = 0; i < 4; ++i) {
    const auto& b = d.beams[static_cast<size_t>(i)];
    j["transducers"].push_back({{"id", i},
                                {"velocity", b.valid ? b.velocity_mps : 0.0},
                                {"distance", b.valid ? b.distance_m : -1.0},
                                {"rssi", -30.0},
                                {"nsd", -90.0},
                                {"beam_valid", b.valid}});
  }
  j["velocity_valid"] = d.valid;
  j["status"] = 0;
  j["format"] = "json_v3.1";
  j["type"] = "velocity";
  j["time_of_validity"] = tov_us;
  j["time_of_transmission"] = tot_us;
  return j.dump();
}

}  // namespace

TEST_CASE("viso live dead reckoning on live sensors: IMU and pressure over MAVLink, the DVL A50 over TCP",
          "[live][dvl][integration]") {
  const auto dir = viso_test::process_temp_dir() / "live_dr";
  std::filesystem::remove_all(dir);
  viso::sim::SimConfig c = viso::sim::make_preset("tank_normal");
  c.duration_s = 10.0;
  c.seed = 9;
  c.camera.enabled = false;
  c.sonar.enabled = false;
  viso::sim::simulate_sequence(c, (dir / "seq").string());
  viso::RunOptions ro;
  ro.sequence = (dir / "seq").string();
  ro.out_dir = (dir / "run").string();
  ro.config.run.mode = "dr";
  ro.config.run.build_map = false;
  ro.write_map = false;
  ro.plots = false;
  viso::run_sequence(ro);

  int imu_port = 0;
  {
    viso::live::UdpReceiver a("127.0.0.1", 0);
    imu_port = a.port();
  }
  DvlServer dvl;
  REQUIRE(dvl.ok());
  viso::LiveOptions lo;
  lo.mavlink_in = viso::live::UdpEndpoint{"127.0.0.1", imu_port};
  lo.dvl_in = viso::live::parse_dvl_endpoint("tcp:127.0.0.1:" + std::to_string(dvl.port()));
  lo.rig = ro.sequence;
  lo.out_dir = (dir / "live").string();
  lo.record_dir = (dir / "recorded").string();
  lo.config = ro.config;
  std::atomic<bool> sent_all{false};
  lo.stop_requested = [&] { return sent_all.load(); };
  viso::LiveResult r;
  std::thread live([&] { r = viso::run_live(lo, nullptr); });
  REQUIRE(dvl.accept_client(5000));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the autopilot's socket opens

  // The vehicle: IMU as HIGHRES_IMU, pressure as SCALED_PRESSURE2 (hPa, its boot clock), each
  // sent at its time; each DVL ping as an A50 report on the DVL's clock (unix-like, microseconds),
  // sent 120 ms after its time of validity, as the A50's processing delays it.
  viso::DatasetReaderOptions o = viso::sequence_reader_options();
  o.use_cameras = false, o.use_sonar = false, o.use_depth = true, o.use_dvl = true;
  viso::DatasetReader reader(ro.sequence, o);
  viso::live::UdpSender to_ap({"127.0.0.1", imu_port});
  constexpr long long kDvlClockUs = 1'700'000'000'000'000LL, kProcessingNs = 120'000'000LL;
  std::deque<std::pair<long long, std::string>> dvl_out;  // (send time, line)
  viso::Measurement m;
  long long t0 = -1, imu_sent = 0, pressure_sent = 0, pings_sent = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  uint8_t seq = 0;
  auto send_dvl_until = [&](long long t) {
    for (; !dvl_out.empty() && dvl_out.front().first <= t; dvl_out.pop_front()) {
      std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(dvl_out.front().first - t0));
      REQUIRE(dvl.send_line(dvl_out.front().second));
      ++pings_sent;
    }
  };
  while (reader.next(&m)) {
    const long long t = viso::timestamp_of(m);
    if (t0 < 0) t0 = t;
    const long long boot_ns = t - t0 + 60'000'000'000LL;  // the autopilot booted a minute before
    send_dvl_until(t);
    std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(t - t0));
    if (const auto* s = std::get_if<viso::ImuSample>(&m)) {
      REQUIRE(
          to_ap.send(viso::live::mavlink::encode(highres_imu(*s, static_cast<uint64_t>(boot_ns / 1000)), seq++, 1, 1)));
      ++imu_sent;
    } else if (const auto* p = std::get_if<viso::PressureSample>(&m)) {
      viso::live::mavlink::ScaledPressure2 sp;
      sp.time_boot_ms = static_cast<uint32_t>(boot_ns / 1'000'000);
      sp.press_abs = static_cast<float>(p->pressure_pa / 100.0);
      sp.temperature = static_cast<int16_t>(std::lround(p->temperature_degc * 100.0));
      REQUIRE(to_ap.send(viso::live::mavlink::encode(sp, seq++, 1, 1)));
      ++pressure_sent;
    } else if (const auto* d = std::get_if<viso::DvlSample>(&m)) {
      const long long tov = kDvlClockUs + t / 1000;
      dvl_out.emplace_back(t + kProcessingNs, a50_report(*d, tov, tov + kProcessingNs / 1000));
    }
  }
  send_dvl_until(std::numeric_limits<long long>::max());
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  sent_all = true;
  live.join();

  INFO(r.init_status);
  for (const auto& w : r.warnings) INFO(w);
  const auto& k = r.counts;
  INFO("dvl in " << k.dvl_in << " fed " << k.dvl_fed << " dropped " << k.dvl_dropped << " of " << pings_sent
                 << "; pressure in " << k.pressure_in << " fed " << k.pressure_fed << " of " << pressure_sent);
  CHECK(k.imu_in >= static_cast<uint64_t>(0.99 * imu_sent));
  CHECK(k.dvl_in == static_cast<uint64_t>(pings_sent));
  // The merge waited for the DVL's late reports: none fell behind it.
  CHECK(k.dvl_fed == k.dvl_in);
  CHECK(k.pressure_fed >= static_cast<uint64_t>(0.95 * pressure_sent));
  REQUIRE(r.init_status.rfind("initialised", 0) == 0);
  CHECK(r.recorded.dvl == k.dvl_in);
  bool dvl_counted = false, imu_counted = false;
  for (const auto& w : r.warnings) {
    dvl_counted |= w.find("dvl-in: 1 connections") == 0 && w.find(" 0 bad lines, 0 clock jumps") != std::string::npos;
    imu_counted |= w.find("mavlink-in:") == 0 && w.find(" 0 clock jumps") != std::string::npos;
  }
  CHECK(dvl_counted);
  CHECK(imu_counted);
  // The offline run's estimate, up to the transport (float IMU and pressure, stamps through the
  // clock offsets): the poses, one per ping, paired in time. The live run's clock is the local
  // one: its offset to the sequence's is the one that pairs the most pings within 2 ms.
  const auto live_p = positions(lo.out_dir + "/trajectory.txt");
  const auto off_p = positions(ro.out_dir + "/trajectory.txt");
  REQUIRE(off_p.size() > 40);
  REQUIRE(!live_p.empty());
  auto paired = [&](long long offset_us, std::vector<double>* dist) {
    int n = 0;
    for (const auto& [t_us, p] : off_p) {
      const auto it = live_p.lower_bound(t_us + offset_us - 2000);
      if (it == live_p.end() || it->first > t_us + offset_us + 2000) continue;
      ++n;
      if (dist) dist->push_back(std::hypot(it->second[0] - p[0], it->second[1] - p[1], it->second[2] - p[2]));
    }
    return n;
  };
  long long best = 0;
  int best_n = -1;
  for (const auto& [t_us, p] : off_p) {
    const int n = paired(live_p.begin()->first - t_us, nullptr);
    if (n > best_n) best_n = n, best = live_p.begin()->first - t_us;
  }
  std::vector<double> d;
  paired(best, &d);
  std::sort(d.begin(), d.end());
  REQUIRE(!d.empty());
  INFO(d.size() << " of " << off_p.size() << " poses paired, median " << d[d.size() / 2] << " m, max " << d.back());
  CHECK(d.size() > 0.9 * off_p.size());
  CHECK(d[d.size() / 2] < 0.01);
  CHECK(d.back() < 0.05);
}
