// nees_sonar: Monte-Carlo NEES of the SIO filter (IMU + sonar updater) on the simulated tank.
// Usage: nees_sonar [runs] [seconds] [point_to_plane 0|1] [min_sigma_m]. Prints the average NEES
// of the 6-dof IMU pose (theta_W, p) over runs and scan times, and the 95% band of a run-mean.
#include <cstdio>
#include <cstdlib>

#include "../sio_sim.h"
#include "viso/filter/chi2.h"

using namespace viso;
using namespace viso::sonar;

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 10;
  const double T = argc > 2 ? std::atof(argv[2]) : 6.0;
  SonarUpdaterParams up;
  up.point_to_plane = argc > 3 && std::atoi(argv[3]) != 0;
  if (argc > 4) up.min_sigma_m = std::atof(argv[4]);
  const std::vector<double> nees = testing::sio_pose_nees(runs, T, up);
  double avg = 0;
  for (double v : nees) avg += v;
  avg /= nees.size();
  const double lo = filter::chi2_quantile(0.025, 6 * runs) / runs, hi = filter::chi2_quantile(0.975, 6 * runs) / runs;
  std::printf("SIO %s (min_sigma %.3f m): %d runs x %.0f s, average pose NEES %.2f (6 dof; 95%% band of a %d-run mean %.2f-%.2f)\n",
              up.point_to_plane ? "point-to-plane" : "point-to-point", up.min_sigma_m, runs, T, avg, runs, lo, hi);
  for (std::size_t i = 0; i < nees.size(); i += std::max<std::size_t>(1, nees.size() / 6))
    std::printf("  scan %3zu: NEES %.2f\n", i, nees[i]);
  return 0;
}
