// `viso info SEQ`: what a sequence folder holds, sensor by sensor.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include "viso/io/csv.h"
#include "viso/io/dataset.h"
#include "viso/tools/commands.h"
#include "viso/tools/event_text.h"
#include "viso/tools/sequence_reader.h"

namespace viso::cli {
namespace {

struct Series {
  std::vector<TimeNs> t;
  double yaml_rate_hz = 0.0;
  std::string type;
};

void print_series(const std::string& name, const Series& s, const SensorCounts& c) {
  std::printf("  %-8s %-8s rows %lld, read %lld, skipped %lld\n", name.c_str(), s.type.c_str(), c.rows, c.emitted,
              c.skipped);
  if (s.t.size() < 2) {
    std::printf("           too few samples to measure a rate\n");
    return;
  }
  const double dur = ns_to_sec(s.t.back() - s.t.front());
  const double mean_rate = (s.t.size() - 1) / dur;
  std::vector<TimeNs> dt(s.t.size() - 1);
  for (size_t i = 1; i < s.t.size(); ++i) dt[i - 1] = s.t[i] - s.t[i - 1];
  std::vector<TimeNs> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const TimeNs period = sorted[sorted.size() / 2];
  const double rate = 1e9 / static_cast<double>(period);
  std::printf("           %.6f s .. %.6f s, duration %.3f s\n", ns_to_sec(s.t.front()), ns_to_sec(s.t.back()), dur);
  std::printf("           rate %.3f Hz measured (median period %.3f ms; %.3f Hz on average, gaps included)", rate,
              period * 1e-6, mean_rate);
  if (s.yaml_rate_hz > 0)
    std::printf(", %.3f Hz in sensor.yaml%s", s.yaml_rate_hz,
                std::abs(rate - s.yaml_rate_hz) > 0.05 * s.yaml_rate_hz ? "  <- differs by more than 5%" : "");
  std::printf("\n");
  int gaps = 0;
  for (size_t i = 0; i < dt.size(); ++i) {
    if (dt[i] > 3 * period) {
      if (gaps < 5) std::printf("           gap of %.3f s after %.6f s\n", ns_to_sec(dt[i]), ns_to_sec(s.t[i]));
      ++gaps;
    }
  }
  std::printf("           gaps longer than 3 periods: %d\n", gaps);
}

int run_info(const std::string& seq) {
  std::vector<std::string> warnings;
  DatasetReaderOptions opt = sequence_reader_options();
  opt.load_images = false;
  opt.use_depth = true;
  opt.use_dvl = true;
  DatasetReader reader(seq, opt, [&](const Event& e) { warnings.push_back(describe(e)); });
  std::map<std::string, Series> series;
  const auto& rig = reader.rig();
  series["imu0"] = {{}, rig.imu0.rate_hz, rig.imu0.sensor_type};
  if (rig.cam0) series["cam0"] = {{}, rig.cam0->rate_hz, "stereo"};
  if (rig.sonar0) series["sonar0"] = {{}, rig.sonar0->rate_hz, rig.sonar0->sensor_type};
  if (rig.depth0) series["depth0"] = {{}, rig.depth0->rate_hz, rig.depth0->sensor_type};
  if (rig.dvl0) series["dvl0"] = {{}, rig.dvl0->rate_hz, rig.dvl0->sensor_type};
  double p_min = 0, p_max = 0;
  long long dvl_valid = 0;
  double alt_min = 0, alt_max = 0, speed_max = 0;
  Measurement m;
  while (reader.next(&m)) {
    if (std::holds_alternative<ImuSample>(m)) {
      series["imu0"].t.push_back(timestamp_of(m));
    } else if (std::holds_alternative<StereoFrame>(m)) {
      series["cam0"].t.push_back(timestamp_of(m));
    } else if (std::holds_alternative<SonarScan>(m)) {
      series["sonar0"].t.push_back(timestamp_of(m));
    } else if (const auto* p = std::get_if<PressureSample>(&m)) {
      p_min = series["depth0"].t.empty() ? p->pressure_pa : std::min(p_min, p->pressure_pa);
      p_max = series["depth0"].t.empty() ? p->pressure_pa : std::max(p_max, p->pressure_pa);
      series["depth0"].t.push_back(p->t_ns);
    } else if (const auto* d = std::get_if<DvlSample>(&m)) {
      if (d->valid) {
        alt_min = dvl_valid == 0 ? d->altitude_m : std::min(alt_min, d->altitude_m);
        alt_max = dvl_valid == 0 ? d->altitude_m : std::max(alt_max, d->altitude_m);
        speed_max = std::max(speed_max, d->v_D_mps.norm());
        ++dvl_valid;
      }
      series["dvl0"].t.push_back(d->t_ns);
    }
  }
  std::printf("sequence %s\n", seq.c_str());
  std::printf("sensors:\n");
  for (const auto& [name, s] : series) {
    auto it = reader.counts().find(name);
    print_series(name, s, it == reader.counts().end() ? SensorCounts{} : it->second);
  }
  if (rig.cam0 && rig.cam0->camera) {
    const auto& K = *rig.cam0->camera;
    std::printf("cameras: %dx%d, fu %.2f fv %.2f cu %.2f cv %.2f, %s\n", K.width, K.height, K.fu, K.fv, K.cu, K.cv,
                rig.cam1 ? "stereo (cam0 + cam1)" : "monocular (cam0)");
    if (K.model == DistortionModel::kEquidistant)
      std::printf("         lens equidistant, k1 k2 k3 k4 [%g, %g, %g, %g]\n", K.dist[0], K.dist[1], K.dist[2],
                  K.dist[3]);
    else
      std::printf("         lens radial-tangential, k1 k2 p1 p2 k3 [%g, %g, %g, %g, %g]\n", K.dist[0], K.dist[1],
                  K.dist[2], K.dist[3], K.dist[4]);
    if (rig.cam1) std::printf("         baseline %.4f m\n", (rig.cam0->T_BS.inverse() * rig.cam1->T_BS).p.norm());
  }
  if (rig.depth0 && rig.depth0->pressure && !series["depth0"].t.empty()) {
    // Depth below the surface, positive down (docs/data_formats.md, "Depth and DVL").
    const PressureSensorParams& q = *rig.depth0->pressure;
    const auto depth_m = [&](double p) {
      return (p - q.surface_pressure_pa) / (q.fluid_density_kg_m3 * q.gravity_m_s2);
    };
    std::printf("depth:   %.1f .. %.1f Pa absolute = %.3f .. %.3f m below the surface (%.0f kg/m^3, surface %.0f Pa)\n",
                p_min, p_max, depth_m(p_min), depth_m(p_max), q.fluid_density_kg_m3, q.surface_pressure_pa);
  }
  if (rig.dvl0 && !series["dvl0"].t.empty()) {
    const auto n = static_cast<double>(series["dvl0"].t.size());
    std::printf(
        "dvl:     %lld of %.0f pings with bottom lock (%.1f %%), altitude %.2f .. %.2f m, speed up to %.2f m/s\n",
        dvl_valid, n, 100.0 * static_cast<double>(dvl_valid) / n, alt_min, alt_max, speed_max);
  }
  const auto& gt = reader.ground_truth();
  if (gt.empty()) {
    std::printf("ground truth: none\n");
  } else {
    std::printf("ground truth: %zu states, %.6f s .. %.6f s\n", gt.size(), ns_to_sec(gt.front().t_ns),
                ns_to_sec(gt.back().t_ns));
    for (const auto& [name, s] : series) {
      if (s.t.empty()) continue;
      const size_t inside =
          std::count_if(s.t.begin(), s.t.end(), [&](TimeNs t) { return t >= gt.front().t_ns && t <= gt.back().t_ns; });
      std::printf("  covers %5.1f%% of %s samples\n", 100.0 * inside / s.t.size(), name.c_str());
    }
  }
  std::printf("warnings: %zu\n", warnings.size());
  for (size_t i = 0; i < warnings.size() && i < 20; ++i) std::printf("  %s\n", warnings[i].c_str());
  if (warnings.size() > 20) std::printf("  ... %zu more\n", warnings.size() - 20);
  return 0;
}

}  // namespace

void register_info(CLI::App& app, ExitCode& rc) {
  auto* cmd = app.add_subcommand("info", "Print what a sequence folder holds: sensors, rates, gaps, missing files");
  auto seq = std::make_shared<std::string>();  // outlives parse, owned by the callback
  cmd->add_option("SEQ", *seq, "sequence folder (EuRoC layout, optionally with sonar0)")->required();
  cmd->callback([&rc, seq]() {
    try {
      rc.value = run_info(*seq);
    } catch (const InputError& e) {
      std::cerr << "viso info: " << e.what() << "\n";
      rc.value = 1;
    }
  });
}

}  // namespace viso::cli
