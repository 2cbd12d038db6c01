#pragma once
// The DVL's pings and sensor.yaml (sim_config.h, DvlSensorSimParams).
#include <cstdint>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/core/messages.h"
#include "viso/sim/sim_config.h"
#include "viso/sim/trajectory.h"
#include "viso/sim/world.h"

namespace viso::sim {

// The instrument's pose on the body: as sensor.yaml states it (true_pose false) or as mounted.
Pose dvl_T_BD(const DvlSensorSimParams& p, bool true_pose);

// Pings from start_offset_s until duration_s, stamped start_ns + their time of validity.
std::vector<DvlSample> simulate_dvl(const Trajectory& traj, const World& world, const DvlSensorSimParams& p,
                                    double duration_s, TimeNs start_ns, std::uint64_t seed);

// dvl0/sensor.yaml: T_BS as stated, the DVL keys.
SensorInfo dvl_sensor_info(const DvlSensorSimParams& p);

}  // namespace viso::sim
