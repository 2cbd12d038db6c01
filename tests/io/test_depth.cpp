// depth0, the pressure sensor of docs/data_formats.md ("Depth and DVL"): its sensor.yaml, its
// data.csv through the reader with bad rows of each kind, and its place in the merge.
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

std::string depth_yaml(const std::string& extra) {
  return std::string("sensor_type: pressure\n") +
         "T_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0.2, 0, 1, 0, 0, 0, 0, 1, -0.1, 0, 0, 0, 1]\n" +
         "rate_hz: 50\n" + extra;
}

// A sequence with an IMU at 100 Hz over 0.1 s and the given depth0 folder.
fs::path write_seq(const std::string& name, const std::string& sensor_yaml, const std::string& csv) {
  return viso_test::write_nav_sequence(name, "depth0", sensor_yaml, csv);
}

}  // namespace

TEST_CASE("depth0 sensor.yaml: read, written back, and refused without density or surface pressure", "[io][depth]") {
  viso_test::ScopedTempDir dir("depth_yaml");
  const std::string path = dir.dir + "/sensor.yaml";
  write_text(path, depth_yaml("noise_pa: 20\nfluid_density_kg_m3: 1025\nsurface_pressure_pa: 101000\n"));
  const SensorInfo s = read_sensor_yaml(path, "depth0");
  REQUIRE(s.pressure);
  CHECK(s.sensor_type == "pressure");
  CHECK(s.pressure->fluid_density_kg_m3 == 1025.0);
  CHECK(s.pressure->surface_pressure_pa == 101000.0);
  CHECK(s.pressure->gravity_m_s2 == 9.81);  // the default
  CHECK(s.T_BS.p.x() == 0.2);
  CHECK(s.T_BS.p.z() == -0.1);
  write_sensor_yaml(dir.dir + "/back.yaml", s);
  const SensorInfo b = read_sensor_yaml(dir.dir + "/back.yaml", "depth0");
  CHECK(b.pressure->noise_pa == 20.0);
  CHECK(b.pressure->fluid_density_kg_m3 == 1025.0);
  CHECK(b.T_BS.p == s.T_BS.p);

  write_text(path, depth_yaml("noise_pa: 20\nsurface_pressure_pa: 101000\n"));
  CHECK_THROWS_WITH(read_sensor_yaml(path, "depth0"), Catch::Contains("fluid_density_kg_m3"));
  write_text(path, depth_yaml("noise_pa: 20\nfluid_density_kg_m3: 1025\n"));
  CHECK_THROWS_WITH(read_sensor_yaml(path, "depth0"), Catch::Contains("surface_pressure_pa"));
  write_text(path, depth_yaml("noise_pa: 20\nfluid_density_kg_m3: 10.25\nsurface_pressure_pa: 101000\n"));
  CHECK_THROWS_WITH(read_sensor_yaml(path, "depth0"), Catch::Contains("500-2000"));
  write_text(path, depth_yaml("noise_pa: -1\nfluid_density_kg_m3: 1025\nsurface_pressure_pa: 101000\n"));
  CHECK_THROWS_WITH(read_sensor_yaml(path, "depth0"), Catch::Contains("noise_pa"));
}

TEST_CASE("depth0 data.csv: samples in time order with the IMU, bad rows skipped and named", "[io][depth]") {
  const std::string yaml = depth_yaml("noise_pa: 20\nfluid_density_kg_m3: 997\nsurface_pressure_pa: 101325\n");
  const std::string csv =
      "#timestamp [ns],pressure [Pa],temperature [degC]\n"
      "1000000000,111325.5,12.5\n"  // on an IMU stamp: after it
      "1015000000,111330,12.5\n"
      "1015000000,111331,12.5\n"  // repeats
      "1010000000,111331,12.5\n"  // backwards
      "1020000000,nan,12.5\n"
      "1030000000,111340\n"   // two columns
      "1040000000,-5,12.5\n"  // not absolute
      "1050000000,111350,12.6\n";
  const fs::path seq = write_seq("depth_rows", yaml, csv);
  DatasetReaderOptions o;
  o.use_depth = true;
  std::vector<Event> events;
  DatasetReader r(seq.string(), o, [&](const Event& e) { events.push_back(e); });
  REQUIRE(r.has_depth());
  CHECK(r.rig().depth0->pressure->fluid_density_kg_m3 == 997.0);
  std::vector<PressureSample> depth;
  std::vector<int> kinds;
  TimeNs last = 0;
  Measurement m;
  while (r.next(&m)) {
    CHECK(timestamp_of(m) >= last);
    last = timestamp_of(m);
    kinds.push_back(static_cast<int>(m.index()));
    if (const auto* p = std::get_if<PressureSample>(&m)) depth.push_back(*p);
  }
  REQUIRE(depth.size() == 3);
  CHECK(depth[0].t_ns == 1000000000LL);
  CHECK(depth[0].pressure_pa == 111325.5);
  CHECK(depth[0].temperature_degc == 12.5);
  CHECK(depth[1].t_ns == 1015000000LL);
  CHECK(depth[2].pressure_pa == 111350.0);
  CHECK(kinds[0] == 0);  // the IMU sample of the same stamp first
  CHECK(kinds[1] == 3);
  CHECK(kinds.size() == 11 + 3);
  const SensorCounts& c = r.counts().at("depth0");
  CHECK(c.rows == 8);
  CHECK(c.skipped == 5);
  CHECK(c.emitted == 3);
  std::string all;
  for (const Event& e : events) all += e.detail + "\n";
  INFO(all);
  CHECK(events.size() == 5);
  for (const char* why : {"data.csv:4: timestamp 1015000000 repeats", "data.csv:5: timestamp 1010000000 goes backwards",
                          "data.csv:6: non-numeric", "data.csv:7: expected 3 columns", "data.csv:8: pressure -5"})
    CHECK(all.find(why) != std::string::npos);
}

TEST_CASE("depth0 is read only when asked, and a folder without sensor.yaml is named", "[io][depth]") {
  const std::string csv = "#timestamp [ns],pressure [Pa],temperature [degC]\n1000000000,111325,12\n";
  {
    // Not asked (the default): the folder's rig is read, its rows are not measurements.
    const fs::path seq = write_seq(
        "depth_off", depth_yaml("noise_pa: 20\nfluid_density_kg_m3: 997\nsurface_pressure_pa: 101325\n"), csv);
    DatasetReader r(seq.string());
    CHECK(r.has_depth());
    Measurement m;
    while (r.next(&m)) CHECK_FALSE(std::holds_alternative<PressureSample>(m));
    CHECK(r.depth_samples().empty());
  }
  {
    // A recording's depth0/data.csv without its sensor.yaml: ignored, saying so; refused when asked.
    const fs::path seq = write_seq("depth_no_yaml", "", csv);
    std::vector<Event> events;
    DatasetReader r(seq.string(), {}, [&](const Event& e) { events.push_back(e); });
    CHECK_FALSE(r.has_depth());
    REQUIRE(events.size() == 1);
    CHECK(events[0].detail.find("depth0/sensor.yaml: missing") != std::string::npos);
    DatasetReaderOptions o;
    o.use_depth = true;
    CHECK_THROWS_AS(DatasetReader(seq.string(), o), InputError);
  }
  {
    // Asked, with a sensor.yaml and no data.csv: stops, naming the file.
    const fs::path seq = write_seq(
        "depth_no_csv", depth_yaml("noise_pa: 20\nfluid_density_kg_m3: 997\nsurface_pressure_pa: 101325\n"), "");
    DatasetReaderOptions o;
    o.use_depth = true;
    CHECK_THROWS_WITH(DatasetReader(seq.string(), o), Catch::Contains("depth0/data.csv: missing"));
  }
}
