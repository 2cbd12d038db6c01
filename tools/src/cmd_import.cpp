// `viso import-bag BAG --out SEQ [--calib DIR]`: a ROS 1 bag to a EuRoC sequence folder;
// `viso export-bag SEQ --out BAG`: the other way; `viso import-kalibr CAMCHAIN --out DIR`: Kalibr's
// calibration as sensor.yaml files.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "viso/io/csv.h"
#include "viso/io/kalibr.h"
#include "viso/io/sensor_yaml.h"
#include "viso/tools/bag_export.h"
#include "viso/tools/bag_import.h"
#include "viso/tools/commands.h"

namespace viso::cli {

void register_import(CLI::App& app, ExitCode& rc) {
  auto* cmd = app.add_subcommand(
      "import-bag",
      "Convert a ROS 1 bag (Imu, Image / CompressedImage, PointCloud2, FluidPressure, TwistWithCovarianceStamped) to a "
      "EuRoC sequence folder");
  auto o = std::make_shared<BagImportOptions>();
  cmd->add_option("bag", o->bag_path, "the .bag file")->required();
  cmd->add_option("--out", o->out_dir, "sequence folder to write")->required();
  cmd->add_option("--calib", o->calib_dir, "folder with <sensor>/sensor.yaml (or mav0/<sensor>/sensor.yaml) to copy");
  cmd->add_option("--imu", o->imu_topic, "sensor_msgs/Imu topic (default: the only one)");
  cmd->add_option("--imu-gyro", o->imu_gyro_topic, "a gyroscope-only Imu topic, merged with --imu-accel's");
  cmd->add_option("--imu-accel", o->imu_accel_topic, "an accelerometer-only Imu topic, merged with --imu-gyro's");
  cmd->add_option("--cam0", o->cam0_topic, "left image topic (default: found by name and type)");
  cmd->add_option("--cam1", o->cam1_topic, "right image topic");
  cmd->add_option("--sonar", o->sonar_topic,
                  "sensor_msgs/PointCloud2 topic in the sonar frame (default: the only one)");
  cmd->add_option("--depth", o->depth_topic,
                  "sensor_msgs/FluidPressure topic, absolute Pa, to depth0 (default: the only one)");
  cmd->add_option("--dvl", o->dvl_topic,
                  "geometry_msgs/TwistWithCovarianceStamped topic, a DVL's velocity, to dvl0 (default: the only one)");
  cmd->add_flag("--bag-time", o->use_bag_time, "use the bag's receive times instead of the header stamps");
  cmd->add_option("--max-pair-offset", o->max_pair_offset_s,
                  "largest stamp difference of a stereo pair, s (default 0.005)");
  cmd->callback([o, &rc] {
    try {
      const BagImportResult r = import_bag(*o, [](double f, long long n) {
        std::fprintf(stderr, "\rviso import-bag: %5.1f%%  %lld messages", 100.0 * f, n);
      });
      std::fprintf(stderr, "\n");
      std::printf("viso import-bag: %s -> %s\n", o->bag_path.c_str(), o->out_dir.c_str());
      for (const BagTopicCount& t : r.topics)
        std::printf("  %-7s %-32s %-28s messages %lld, written %lld, skipped %lld\n", t.sensor.c_str(), t.topic.c_str(),
                    t.type.c_str(), t.messages, t.written, t.skipped);
      if (r.stereo_pairs > 0) std::printf("  stereo pairs %lld\n", r.stereo_pairs);
      for (const auto& n : r.notes) std::printf("  %s\n", n.c_str());
      if (!r.warnings.empty()) {
        std::printf("  %zu warnings:\n", r.warnings.size());
        for (const auto& w : r.warnings) std::printf("    %s\n", w.c_str());
      }
      rc.value = 0;
    } catch (const InputError& e) {
      std::fprintf(stderr, "\nviso import-bag: error: %s\n", e.what());
      rc.value = 2;
    }
  });

  auto e = std::make_shared<BagExportOptions>();
  auto* ex = app.add_subcommand("export-bag", "Write a sequence folder as a ROS 1 bag (Imu, Image, PointCloud2)");
  ex->add_option("seq", e->seq_dir, "the sequence folder")->required();
  ex->add_option("--out", e->bag_path, "the .bag file to write")->required();
  ex->add_flag("--compressed-images", e->compressed_images, "images as PNG CompressedImage (default: raw Image)");
  ex->add_option("--compression", e->compression, "chunk compression: none, bz2 or lz4")->capture_default_str();
  ex->callback([e, &rc] {
    try {
      const BagExportResult r =
          export_bag(*e, [](double f) { std::fprintf(stderr, "\rviso export-bag: %5.1f%%", 100.0 * f); });
      std::fprintf(stderr, "\n");
      std::printf(
          "viso export-bag: %s -> %s: %lld IMU, %lld stereo frames, %lld sonar scans, %lld pressure, %lld DVL pings\n",
          e->seq_dir.c_str(), e->bag_path.c_str(), r.imu, r.stereo_frames, r.scans, r.pressure, r.dvl);
      rc.value = 0;
    } catch (const InputError& err) {
      std::fprintf(stderr, "\nviso export-bag: error: %s\n", err.what());
      rc.value = 2;
    }
  });

  struct KalibrArgs {
    std::string camchain, imu, out;
    double camera_rate_hz = 0.0;
  };
  auto ka = std::make_shared<KalibrArgs>();
  auto* kc =
      app.add_subcommand("import-kalibr", "Write Kalibr's camchain-imucam.yaml (and imu.yaml) as sensor.yaml files");
  kc->add_option("camchain", ka->camchain, "Kalibr's camchain-imucam.yaml")->required();
  kc->add_option("--imu", ka->imu, "Kalibr's imu.yaml (noise densities and random walks)");
  kc->add_option("--camera-rate", ka->camera_rate_hz, "the cameras' frame rate, Hz (Kalibr does not record it)");
  kc->add_option("--out", ka->out, "folder to write mav0/<sensor>/sensor.yaml in (a --rig or --calib folder)")
      ->required();
  kc->callback([ka, &rc] {
    try {
      const KalibrRig k = read_kalibr(ka->camchain, ka->imu, ka->camera_rate_hz);
      std::vector<SensorInfo> all = {k.cam0};
      if (k.cam1) all.push_back(*k.cam1);
      if (k.imu0) all.push_back(*k.imu0);
      for (const SensorInfo& s : all) {
        const std::string dir = ka->out + "/mav0/" + s.name;
        std::filesystem::create_directories(dir);
        write_sensor_yaml(dir + "/sensor.yaml", s);
        std::printf("viso import-kalibr: %s/sensor.yaml\n", dir.c_str());
      }
      if (!k.imu0) std::printf("  no --imu: imu0/sensor.yaml (the IMU's noise) is still to write\n");
      rc.value = 0;
    } catch (const InputError& err) {
      std::fprintf(stderr, "viso import-kalibr: error: %s\n", err.what());
      rc.value = 2;
    }
  });
}

}  // namespace viso::cli
