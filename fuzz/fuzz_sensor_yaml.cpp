// sensor.yaml on arbitrary bytes, read as one kind of sensor (imu0, cam0, sonar0, depth0, dvl0, picked
// by the input's length, which matters only where the file names no sensor_type): a SensorInfo
// or an InputError.
#include <cstdlib>

#include "input_file.h"
#include "viso/core/errors.h"
#include "viso/io/sensor_yaml.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz_input_file(data, size, "sensor.yaml");
  const char* names[5] = {"imu0", "cam0", "sonar0", "depth0", "dvl0"};
  try {
    const viso::SensorInfo s = viso::read_sensor_yaml(path, names[size % 5]);
    if (!s.T_BS.R.allFinite() || !s.T_BS.p.allFinite()) std::abort();
    if (s.pressure && !(s.pressure->fluid_density_kg_m3 > 0.0 && s.pressure->noise_pa > 0.0)) std::abort();
    if (s.dvl && !(s.dvl->beam_sigma_m_s > 0.0 && s.dvl->range_max_m > s.dvl->range_min_m)) std::abort();
  } catch (const viso::InputError&) {
  }
  return 0;
}
