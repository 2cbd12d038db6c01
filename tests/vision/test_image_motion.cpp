// ImageMotionMeter: the median feature motion over the still window against the motion the
// synthetic tracks were given.
#include <catch2/catch.hpp>
#include <random>

#include "viso/vision/image_motion.h"

using namespace viso;
using namespace viso::vision;

namespace {

constexpr double kFu = 420.0;  // px per normalised unit

// n features at fixed random positions, moved by v_px_s (px per second) and a tracker jitter of
// jitter_px per axis at 20 Hz; ids first_id .. first_id + n - 1.
FrameTracks frame_at(int k, int n, double v_px_s, double jitter_px, std::uint64_t first_id, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-0.8, 0.8);
  std::normal_distribution<double> N(0.0, 1.0);
  std::mt19937 pos_rng(1234);  // the same positions every frame
  FrameTracks f;
  f.t_ns = sec_to_ns(50.0 + 0.05 * k);
  for (int i = 0; i < n; ++i) {
    FeatureObservation o;
    o.id = first_id + static_cast<std::uint64_t>(i);
    const Eigen::Vector2d xy0(U(pos_rng), U(pos_rng));
    o.xy_left = xy0 + Eigen::Vector2d(v_px_s * 0.05 * k, 0.0) / kFu + Eigen::Vector2d(N(rng), N(rng)) * jitter_px / kFu;
    f.observations.push_back(o);
  }
  return f;
}

}  // namespace

TEST_CASE("image motion: a still camera's jitter stays below the limit, a moving one's motion is measured",
          "[vision][image_motion]") {
  std::mt19937 rng(5);
  ImageMotionParams p;
  SECTION("still, 0.3 px jitter") {
    ImageMotionMeter m(p, kFu);
    for (int k = 0; k <= 40; ++k) m.add(frame_at(k, 80, 0.0, 0.3, 0, rng), 1.0);
    const auto mo = m.motion();
    REQUIRE(mo.has_value());
    // Difference of two jittered positions: Rayleigh with sigma 0.3 * sqrt(2); its median is
    // 1.18 sigma = 0.50 px. The largest of 20 frame pairs' medians stays well under 2 px.
    CHECK(mo->median_px < 0.8);
    CHECK(mo->median_px > 0.3);
    CHECK(mo->features == 80);
  }
  SECTION("moving at 5 px/s") {
    ImageMotionMeter m(p, kFu);
    for (int k = 0; k <= 40; ++k) m.add(frame_at(k, 80, 5.0, 0.3, 0, rng), 1.0);
    const auto mo = m.motion();
    REQUIRE(mo.has_value());
    // The window holds the newest frame and the 20 before it (1 s): 5 px, plus jitter.
    CHECK(ns_to_sec(mo->t_to_ns - mo->t_from_ns) == Approx(1.0).margin(1e-6));
    CHECK(mo->median_px == Approx(5.0).margin(0.3));
    CHECK(mo->median_px > p.max_median_px);
  }
  SECTION("no shared features: no evidence") {
    ImageMotionMeter m(p, kFu);
    for (int k = 0; k <= 5; ++k) m.add(frame_at(k, 80, 0.0, 0.3, 1000u * k, rng), 1.0);
    CHECK_FALSE(m.motion().has_value());
  }
  SECTION("fewer shared features than min_features: no evidence") {
    ImageMotionMeter m(p, kFu);
    for (int k = 0; k <= 5; ++k) m.add(frame_at(k, p.min_features - 1, 30.0, 0.3, 0, rng), 1.0);
    CHECK_FALSE(m.motion().has_value());
  }
  SECTION("a frame out of order starts the window again") {
    ImageMotionMeter m(p, kFu);
    for (int k = 0; k <= 10; ++k) m.add(frame_at(k, 80, 30.0, 0.3, 0, rng), 1.0);
    REQUIRE(m.motion().has_value());
    m.add(frame_at(3, 80, 30.0, 0.3, 0, rng), 1.0);
    CHECK_FALSE(m.motion().has_value());
  }
}
