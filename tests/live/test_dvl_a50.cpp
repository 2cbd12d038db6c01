// The DVL A50's TCP JSON reports: a velocity report becomes the ping the dvl0 format describes
// (invalid beams' -1 written as 0), its stamp is time_of_validity on the local clock (the offset
// taken from time_of_transmission), bad lines are dropped and counted, and the client reads a
// real loopback TCP server, reconnecting when it closes.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "viso/live/dvl_a50.h"

using viso::DvlSample;
using viso::live::DvlA50Decoder;
using viso::live::DvlA50Params;

namespace {

// A velocity report as the A50 writes it (json_v3.1), from the documented fields.
nlohmann::json report(long long tov_us, long long tot_us, bool valid = true) {
  nlohmann::json j;
  j["time"] = 106.39;
  j["vx"] = valid ? 0.25 : 0.0;
  j["vy"] = valid ? -0.04 : 0.0;
  j["vz"] = valid ? 0.01 : 0.0;
  j["fom"] = valid ? 0.0021 : 0.0;
  j["covariance"] = {{1e-5, 0, 0}, {0, 1e-5, 0}, {0, 0, 1e-5}};
  j["altitude"] = valid ? 1.42 : -1.0;
  for (int i = 0; i < 4; ++i) {
    const bool bv = valid && i != 2;  // beam 2 lost: a 3-beam solution
    j["transducers"].push_back({{"id", i},
                                {"velocity", bv ? 0.1 * (i + 1) : 0.0},
                                {"distance", bv ? 1.5 + 0.1 * i : -1.0},
                                {"rssi", -31.2},
                                {"nsd", -89.5},
                                {"beam_valid", bv}});
  }
  j["velocity_valid"] = valid;
  j["status"] = 0;
  j["format"] = "json_v3.1";
  j["type"] = "velocity";
  j["time_of_validity"] = tov_us;
  j["time_of_transmission"] = tot_us;
  return j;
}

std::vector<DvlSample> feed(DvlA50Decoder& d, const std::string& bytes, int64_t arrival_ns) {
  std::vector<DvlSample> out;
  d.on_bytes(bytes.data(), bytes.size(), arrival_ns, [&](const DvlSample& s) { out.push_back(s); });
  return out;
}

}  // namespace

TEST_CASE("DVL A50 report: the ping's fields, invalid beams as 0, the stamp on the local clock", "[live][dvl]") {
  DvlA50Decoder d(DvlA50Params{});
  const long long tov = 1'638'191'471'563'017LL, tot = tov + 189'319;  // 189 ms of processing
  const int64_t arrival = 5'000'000'000LL;                             // the local clock
  const auto pings = feed(d, report(tov, tot).dump() + "\n", arrival);
  REQUIRE(pings.size() == 1);
  const DvlSample& p = pings[0];
  CHECK(p.valid);
  CHECK(p.has_beams);
  CHECK(p.v_D_mps.x() == 0.25);
  CHECK(p.v_D_mps.y() == -0.04);
  CHECK(p.v_D_mps.z() == 0.01);
  CHECK(p.fom_mps == 0.0021);
  CHECK(p.altitude_m == 1.42);
  for (int i = 0; i < 4; ++i) {
    const auto& b = p.beams[static_cast<size_t>(i)];
    CHECK(b.valid == (i != 2));
    CHECK(b.velocity_mps == Approx(i == 2 ? 0.0 : 0.1 * (i + 1)));
    CHECK(b.distance_m == Approx(i == 2 ? 0.0 : 1.5 + 0.1 * i));  // the A50's -1 is 0 in dvl0
  }
  // The first report: transmission = arrival (the smallest transport seen), so validity is the
  // processing time before the arrival.
  CHECK(p.t_ns == arrival - 189'319'000LL);

  // A later report that took 3 ms longer to arrive keeps the offset (the smallest delay).
  const auto later = feed(d, report(tov + 100'000, tot + 100'000).dump() + "\n", arrival + 103'000'000LL);
  REQUIRE(later.size() == 1);
  CHECK(later[0].t_ns == p.t_ns + 100'000'000LL);

  // Without bottom lock: an invalid ping, its numbers 0.
  const auto lost = feed(d, report(tov + 200'000, tot + 200'000, false).dump() + "\r\n", arrival + 200'000'000LL);
  REQUIRE(lost.size() == 1);
  CHECK_FALSE(lost[0].valid);
  CHECK(lost[0].altitude_m == 0.0);
  CHECK(lost[0].v_D_mps.isZero());
  for (const auto& b : lost[0].beams) CHECK_FALSE(b.valid);
  CHECK(d.counts().pings == 3);
  CHECK(d.counts().pings_invalid == 1);
  CHECK(d.counts().bad == 0);
}

TEST_CASE("DVL A50 reports: split reads, other reports, and every kind of bad line", "[live][dvl]") {
  DvlA50Params params;
  params.max_line_bytes = 4096;
  DvlA50Decoder d(params);
  long long tov = 1'700'000'000'000'000LL;
  auto next = [&] {
    tov += 100'000;
    return report(tov, tov + 150'000);
  };
  std::string all;
  all += next().dump() + "\n";  // good
  const long long first_tov = tov;
  all += R"({"type":"position_local","x":1.0,"y":2.0,"z":0.5,"ts":12.5})"
         "\n";  // dead reckoning: other
  all += R"({"response_to":"get_config","success":true,"type":"response"})"
         "\n";
  all += "not json at all\n";
  all += std::string(5000, 'x') + "\n";  // over the cap
  auto j = next();
  j.erase("vx");
  all += j.dump() + "\n";
  j = next();
  j["transducers"][1]["id"] = 0;  // id repeated
  all += j.dump() + "\n";
  j = next();
  j["transducers"][3]["beam_valid"] = false;  // valid with 2 beams
  all += j.dump() + "\n";
  j = next();
  j["vx"] = 35.0;  // no ROV
  all += j.dump() + "\n";
  j = next();
  j["vz"] = "0.1";  // a string
  all += j.dump() + "\n";
  all += R"({"type":"velocity","vx":NaN})"
         "\n";                                          // not JSON
  j = report(first_tov - 50'000, first_tov + 100'000);  // validity behind the last good ping
  all += j.dump() + "\n";
  all += "\n";                         // empty lines are nothing
  all += next().dump() + "\n";         // good
  all += next().dump().substr(0, 40);  // a partial line: waits for the rest
  // Fed in 7-byte pieces, as a TCP stream may cut it.
  std::vector<DvlSample> pings;
  const int64_t arrival = 1'000'000'000LL;
  for (size_t i = 0; i < all.size(); i += 7)
    d.on_bytes(all.data() + i, std::min<size_t>(7, all.size() - i), arrival + static_cast<int64_t>(i),
               [&](const DvlSample& s) { pings.push_back(s); });
  CHECK(pings.size() == 2);
  const auto& c = d.counts();
  CHECK(c.other == 2);
  CHECK(c.bad == 9);
  CHECK(c.pings == 2);
  CHECK(d.first_bad().find("line 4: not a JSON object") == 0);
  for (size_t i = 1; i < pings.size(); ++i) CHECK(pings[i].t_ns > pings[i - 1].t_ns);
}

TEST_CASE("DVL A50 endpoints: tcp:HOST[:PORT]", "[live][dvl]") {
  CHECK(viso::live::parse_dvl_endpoint("tcp:192.168.194.95").port == 16171);
  CHECK(viso::live::parse_dvl_endpoint("tcp:192.168.194.95").host == "192.168.194.95");
  CHECK(viso::live::parse_dvl_endpoint("tcp:dvl.local:9000").port == 9000);
  for (const char* bad : {"192.168.194.95", "tcp:", "tcp::16171", "tcp:host:0", "tcp:host:x", "udp:host:1"})
    CHECK_THROWS_AS(viso::live::parse_dvl_endpoint(bad), std::invalid_argument);
}

TEST_CASE("DVL A50 over a real loopback TCP connection: pings read, a closed connection reconnected",
          "[live][dvl][integration]") {
  // The DVL's side: a listening socket on a free loopback port.
  const int srv = socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(srv >= 0);
  const int one = 1;
  setsockopt(srv, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(bind(srv, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0);
  REQUIRE(listen(srv, 2) == 0);
  socklen_t len = sizeof(a);
  getsockname(srv, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);

  std::mutex m;
  std::vector<DvlSample> got;
  DvlA50Params p = viso::live::parse_dvl_endpoint("tcp:127.0.0.1:" + std::to_string(port));
  p.reconnect_s = 0.2;
  viso::live::DvlA50Source source(p, [&](const DvlSample& s) {
    std::lock_guard<std::mutex> l(m);
    got.push_back(s);
  });
  auto accept_one = [&] {
    pollfd pfd{srv, POLLIN, 0};
    REQUIRE(poll(&pfd, 1, 5000) == 1);
    return accept(srv, nullptr, nullptr);
  };
  auto send_all = [](int fd, const std::string& s) {
    REQUIRE(send(fd, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size()));
  };
  long long tov = 1'700'000'000'000'000LL;
  // Reports at the DVL's 8 Hz (its clock runs at the wall clock's rate: the stamps map through
  // their arrival). First connection: 5 reports (one with garbage between), then the DVL closes
  // it mid-line.
  int c = accept_one();
  REQUIRE(c >= 0);
  for (int i = 0; i < 5; ++i) {
    tov += 125'000;
    send_all(c, report(tov, tov + 120'000).dump() + "\n" + (i == 2 ? "garbage\n" : ""));
    std::this_thread::sleep_for(std::chrono::milliseconds(125));
  }
  send_all(c, report(tov + 1, tov + 2).dump().substr(0, 50));
  close(c);
  // The client comes back; 3 more reports on the new connection.
  c = accept_one();
  REQUIRE(c >= 0);
  tov += 400'000;  // the time the DVL was away
  for (int i = 0; i < 3; ++i) {
    tov += 125'000;
    send_all(c, report(tov, tov + 120'000).dump() + "\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(125));
  }
  for (int i = 0; i < 100; ++i) {
    {
      std::lock_guard<std::mutex> l(m);
      if (got.size() >= 8) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  source.stop();
  close(c);
  close(srv);
  const auto k = source.counts();
  CHECK(got.size() == 8);
  CHECK(k.connects == 2);
  CHECK(k.pings == 8);
  CHECK(k.bad == 1);  // the garbage line; the cut line died with its connection
  CHECK(source.status().find("dropped line 4: not a JSON object") != std::string::npos);
}
