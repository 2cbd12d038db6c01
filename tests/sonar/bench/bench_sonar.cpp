// bench_sonar: time per sonar scan by stage on the real recording ship_short.sonar and on a
// simulated tank sequence. Usage: bench_sonar [repeats]. Prints a table (this is a program).
#include <cstdio>
#include <cstdlib>
#include <random>

#include "../sonar_sim.h"
#include "viso/sonar/sonar_benchmark.h"
#include "viso/sonar/sonar_file.h"

using namespace viso;
using namespace viso::sonar;

namespace {

void row(const char* name, const StageTiming& t) {
  std::printf("  %-13s mean %7.3f ms   p99 %7.3f ms   max %7.3f ms   (n=%d)\n", name, t.mean_ms,
              t.p99_ms, t.max_ms, t.n);
}

void print(const char* title, const SonarOdometryBenchmark& b) {
  std::printf("%s: %d scans, %d registered, %.0f points, %.0f features, %.0f matches per scan\n",
              title, b.scans, b.registered, b.mean_points, b.mean_features, b.mean_matches);
  row("preprocess", b.preprocess);
  row("features", b.features);
  row("association", b.association);
  row("registration", b.registration);
  row("total", b.total);
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 20;
  const SonarRecording rec = read_sonar_recording(std::string(VISO_SHARED_DATA) + "/ship_short.sonar");
  print("ship_short.sonar (real)", benchmark_sonar_odometry(rec.scans, SonarOdometryParams{}, repeats));

  std::mt19937 rng(1);
  const auto sc = testing::tank_scene();
  std::vector<SonarScan> sim;
  for (int k = 0; k < 50; ++k) {
    const double t = 0.2 * k;
    SonarScan s = testing::simulate_scan(
        sc, testing::sonar_pose(Vec3(0.25 * t, 0.4 * std::sin(0.5 * t), 0.0), 0.1 * t - 0.3), &rng, 0.01);
    s.t_ns = static_cast<TimeNs>(t * 1e9);
    sim.push_back(std::move(s));
  }
  print("simulated tank", benchmark_sonar_odometry(sim, SonarOdometryParams{}, std::max(1, repeats / 5)));
  return 0;
}
