// dvl0, the DVL of docs/data_formats.md ("Depth and DVL"): its sensor.yaml, its data.csv written
// and read back through the reader, bad rows of each kind skipped and named, and its place in the
// merge.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../common/nav_sequence.h"
#include "../common/process_temp_dir.h"
#include "viso/core/errors.h"
#include "viso/io/dataset.h"
#include "viso/io/sensor_yaml.h"

namespace fs = std::filesystem;
using namespace viso;

namespace {

using viso_test::write_text;

std::string dvl_yaml(const std::string& extra) {
  return std::string("%YAML:1.0\nsensor_type: dvl\n") +
         "T_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0.05, 0, -1, 0, 0, 0, 0, -1, -0.16, 0, 0, 0, 1]\n" +
         "rate_hz: 15\n" + extra;
}

// A sequence with an IMU at 100 Hz over 0.1 s and the given dvl0 folder.
fs::path write_seq(const std::string& name, const std::string& sensor_yaml, const std::string& csv) {
  return viso_test::write_nav_sequence(name, "dvl0", sensor_yaml, csv);
}

// One row: t, v_D, fom, altitude, valid, then per beam v, distance, valid.
std::string row(const std::string& t, const std::string& rest) { return t + "," + rest + "\n"; }
const char* kGood = "0.1,-0.02,0.01,0.015,1.2,1,0.05,1.3,1,0.04,1.3,1,-0.03,1.31,1,-0.02,1.29,1";

}  // namespace

TEST_CASE("dvl0 sensor.yaml: read, written back, and refused with a bad beam angle or no sigma", "[io][dvl]") {
  viso_test::ScopedTempDir dir("dvl_yaml");
  const std::string path = dir.dir + "/sensor.yaml";
  write_text(path, dvl_yaml("beam_angle_deg: 25\nbeam_sigma_m_s: 0.008\nscale_error: 0.003\n"));
  const SensorInfo s = read_sensor_yaml(path, "dvl0");
  REQUIRE(s.dvl);
  CHECK(s.sensor_type == "dvl");
  CHECK(s.dvl->beam_angle_deg == 25.0);
  CHECK(s.dvl->beam_sigma_m_s == 0.008);
  CHECK(s.dvl->scale_error == 0.003);
  CHECK(s.dvl->range_max_m == 50.0);  // the default
  CHECK(s.T_BS.R(2, 2) == -1.0);      // facing down
  write_sensor_yaml(dir.dir + "/back.yaml", s);
  const SensorInfo b = read_sensor_yaml(dir.dir + "/back.yaml", "dvl0");
  CHECK(b.dvl->beam_angle_deg == 25.0);
  CHECK(b.dvl->scale_error == 0.003);
  CHECK(b.T_BS.p == s.T_BS.p);

  write_text(path, dvl_yaml("beam_angle_deg: 22.5\n"));
  CHECK_THROWS_WITH(read_sensor_yaml(path, "dvl0"), Catch::Contains("beam_sigma_m_s"));
  write_text(path, dvl_yaml("beam_angle_deg: 75\nbeam_sigma_m_s: 0.01\n"));
  CHECK_THROWS_WITH(read_sensor_yaml(path, "dvl0"), Catch::Contains("beam_angle_deg"));
  write_text(path, dvl_yaml("beam_sigma_m_s: 0.01\nrange_min_m: 5\nrange_max_m: 1\n"));
  CHECK_THROWS_WITH(read_sensor_yaml(path, "dvl0"), Catch::Contains("range_max_m"));
}

TEST_CASE("dvl0 data.csv: the writer's pings read back in time order, bad rows skipped and named", "[io][dvl]") {
  // The writer's file (written in a sequence of its own, then copied), then bad rows appended.
  const fs::path seq = write_seq("dvl_rows", dvl_yaml("beam_sigma_m_s: 0.01\n"), "");
  const fs::path written = viso_test::process_temp_dir() / "dvl_rows_written";
  fs::remove_all(written);
  {
    DatasetWriter w(written.string());
    DvlSample d;
    d.t_ns = 1000000000LL;  // on an IMU stamp: after it
    d.v_D_mps = Vec3(0.1, -0.02, 0.01);
    d.fom_mps = 0.015, d.altitude_m = 1.2, d.valid = true, d.has_beams = true;
    for (int i = 0; i < 4; ++i) d.beams[i] = {0.01 * (i + 1), 1.3 + 0.01 * i, i != 2};
    w.add_dvl(d);
    d.t_ns = 1025000000LL, d.valid = false;
    for (DvlBeam& b : d.beams) b = DvlBeam{};
    d.v_D_mps.setZero(), d.fom_mps = 0, d.altitude_m = 0;
    w.add_dvl(d);
    w.close();
  }
  fs::copy_file(written / "mav0/dvl0/data.csv", seq / "mav0/dvl0/data.csv");
  {
    std::ofstream csv(seq / "mav0/dvl0/data.csv", std::ios::app);
    csv << row("1025000000", kGood)                                                     // repeats
        << row("1030000000", "0.1,nan,0.01,0.015,1.2,1,0,0,0,0,0,0,0,0,0,0,0,0")        // NaN
        << row("1040000000", "0.1,0,0")                                                 // columns
        << row("1050000000", "0.1,0,0,0.01,1.2,2,0,0,0,0,0,0,0,0,0,0,0,0")              // flag 2
        << row("1060000000", "0.1,0,0,0.01,1.2,1,0.1,1.3,1,0.1,1.3,0,0.1,1.3,0,0,0,0")  // 1 beam
        << row("1070000000", "30,0,0,0.01,1.2,1,0.1,1.3,1,0.1,1.3,1,0.1,1.3,1,0,0,0")   // 30 m/s
        << row("1080000000", "0.1,0,0,0.01,-1,1,0.1,1.3,1,0.1,1.3,1,0.1,1.3,1,0,0,0")   // altitude
        << row("1090000000", kGood);
  }
  DatasetReaderOptions o;
  o.use_dvl = true;
  std::vector<Event> events;
  DatasetReader r(seq.string(), o, [&](const Event& e) { events.push_back(e); });
  REQUIRE(r.has_dvl());
  CHECK(r.rig().dvl0->dvl->beam_sigma_m_s == 0.01);
  std::vector<DvlSample> pings;
  std::vector<int> kinds;
  TimeNs last = 0;
  Measurement m;
  while (r.next(&m)) {
    CHECK(timestamp_of(m) >= last);
    last = timestamp_of(m);
    kinds.push_back(static_cast<int>(m.index()));
    if (const auto* p = std::get_if<DvlSample>(&m)) pings.push_back(*p);
  }
  REQUIRE(pings.size() == 3);
  CHECK(pings[0].t_ns == 1000000000LL);
  CHECK(pings[0].valid);
  CHECK(pings[0].has_beams);
  CHECK(pings[0].v_D_mps.x() == Approx(0.1));
  CHECK(pings[0].altitude_m == Approx(1.2));
  CHECK(pings[0].beams[1].velocity_mps == Approx(0.02));
  CHECK(pings[0].beams[3].distance_m == Approx(1.33));
  CHECK_FALSE(pings[0].beams[2].valid);
  CHECK_FALSE(pings[1].valid);  // an invalid ping is a measurement too (it tells a lost bottom lock)
  CHECK(pings[2].t_ns == 1090000000LL);
  CHECK(kinds[0] == 0);  // the IMU sample of the same stamp first
  CHECK(kinds[1] == 4);
  const SensorCounts& c = r.counts().at("dvl0");
  CHECK(c.rows == 10);
  CHECK(c.skipped == 7);
  CHECK(c.emitted == 3);
  std::string all;
  for (const Event& e : events) all += e.detail + "\n";
  INFO(all);
  CHECK(events.size() == 7);
  for (const char* why :
       {"data.csv:4: timestamp 1025000000 repeats", "data.csv:5: non-numeric", "data.csv:6: expected 19 columns",
        "data.csv:7: a validity flag", "data.csv:8: marked valid with 1 valid beams", "data.csv:9: a velocity over 20",
        "data.csv:10: a negative"})
    CHECK(all.find(why) != std::string::npos);
}

TEST_CASE("dvl0 is read only when asked, and when asked a missing data.csv stops the run", "[io][dvl]") {
  const std::string yaml = dvl_yaml("beam_sigma_m_s: 0.01\n");
  {
    const fs::path seq = write_seq("dvl_off", yaml, "#t\n" + row("1000000000", kGood));
    DatasetReader r(seq.string());
    CHECK(r.has_dvl());
    Measurement m;
    while (r.next(&m)) CHECK_FALSE(std::holds_alternative<DvlSample>(m));
  }
  {
    const fs::path seq = write_seq("dvl_no_csv", yaml, "");
    DatasetReaderOptions o;
    o.use_dvl = true;
    CHECK_THROWS_WITH(DatasetReader(seq.string(), o), Catch::Contains("dvl0/data.csv: missing"));
  }
  {
    // A sensor.yaml of another kind in dvl0/.
    const fs::path seq = write_seq("dvl_wrong_type",
                                   "sensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, "
                                   "0, 1, 0, 0, 0, 0, 1]\ngyroscope_noise_density: 1\ngyroscope_random_walk: "
                                   "1\naccelerometer_noise_density: 1\naccelerometer_random_walk: 1\n",
                                   "");
    DatasetReaderOptions o;
    o.use_dvl = true;
    CHECK_THROWS_WITH(DatasetReader(seq.string(), o), Catch::Contains("not a DVL"));
  }
}
