#include "viso/io/sensor_yaml.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <utility>

#include "viso/io/csv.h"

namespace viso {
namespace {

struct Ctx {
  const std::string& path;
  std::string err(const std::string& key, const std::string& what) const {
    return path + ": key '" + key + "': " + what;
  }
};

const YAML::Node require(const YAML::Node& root, const std::string& key, const Ctx& c) {
  const YAML::Node n = root[key];
  if (!n) throw InputError(c.err(key, "missing required key"));
  return n;
}

double as_double(const YAML::Node& n, const std::string& key, const Ctx& c) {
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) throw InputError(c.err(key, "not a finite number"));
    return v;
  } catch (const YAML::Exception&) {
    throw InputError(c.err(key, "expected a number"));
  }
}

std::vector<double> as_doubles(const YAML::Node& n, const std::string& key, const Ctx& c, size_t expected) {
  if (!n.IsSequence()) throw InputError(c.err(key, "expected a list"));
  std::vector<double> v;
  for (const auto& e : n) v.push_back(as_double(e, key, c));
  if (expected && v.size() != expected)
    throw InputError(c.err(key, "expected " + std::to_string(expected) + " values, found " + std::to_string(v.size())));
  return v;
}

std::string as_string(const YAML::Node& n, const std::string& key, const Ctx& c) {
  if (!n.IsScalar()) throw InputError(c.err(key, "expected a word, found a list or a mapping"));
  return n.Scalar();
}

Pose read_matrix4(const YAML::Node& n, const std::string& key, const Ctx& c) {
  const YAML::Node data = n.IsMap() ? n["data"] : n;
  if (!data) throw InputError(c.err(key, "missing 'data'"));
  const std::vector<double> d = as_doubles(data, key + ".data", c, 16);
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) T(r, k) = d[r * 4 + k];
  const Mat3 R = T.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Mat3::Identity()).norm() > 1e-3 || R.determinant() < 0.0)
    throw InputError(c.err(key, "rotation part is not orthonormal"));
  // Files print 6-9 digits: project back onto SO(3) so products stay exact rotations.
  return Pose(orthonormalize(R), Vec3(T.topRightCorner<3, 1>()));
}

}  // namespace

std::string read_yaml_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open file");
  std::stringstream ss;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (first && line.rfind("%YAML", 0) == 0) {
      first = false;
      continue;  // OpenCV directive "%YAML:1.0"
    }
    first = false;
    ss << line << '\n';
  }
  return ss.str();
}

SensorInfo read_sensor_yaml(const std::string& path, const std::string& name) {
  const Ctx c{path};
  YAML::Node root;
  try {
    root = YAML::Load(read_yaml_text(path));
  } catch (const YAML::Exception& e) {
    throw InputError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(path + ": not a YAML mapping");
  SensorInfo s;
  s.name = name;
  if (root["sensor_type"]) s.sensor_type = as_string(root["sensor_type"], "sensor_type", c);
  if (root["comment"] && root["comment"].IsScalar()) s.comment = root["comment"].Scalar();
  if (s.sensor_type.empty()) {
    // EuRoC's ground-truth and Leica files have other types; infer from the folder name.
    if (name.rfind("cam", 0) == 0)
      s.sensor_type = "camera";
    else if (name.rfind("imu", 0) == 0)
      s.sensor_type = "imu";
    else if (name.rfind("sonar", 0) == 0)
      s.sensor_type = "sonar3d";
    else if (name.rfind("depth", 0) == 0)
      s.sensor_type = "pressure";
    else if (name.rfind("dvl", 0) == 0)
      s.sensor_type = "dvl";
  }
  s.T_BS = read_matrix4(require(root, "T_BS", c), "T_BS", c);
  if (root["rate_hz"]) s.rate_hz = as_double(root["rate_hz"], "rate_hz", c);
  if (root["time_offset_s"])
    s.time_offset_ns = static_cast<TimeNs>(std::llround(as_double(root["time_offset_s"], "time_offset_s", c) * 1e9));

  if (s.sensor_type == "camera") {
    CameraIntrinsics K;
    const auto res = as_doubles(require(root, "resolution", c), "resolution", c, 2);
    if (!(res[0] >= 1.0 && res[0] <= 65535.0 && res[0] == std::floor(res[0]) && res[1] >= 1.0 && res[1] <= 65535.0 &&
          res[1] == std::floor(res[1])))
      throw InputError(c.err("resolution", "expected [width, height] in whole pixels, 1-65535"));
    K.width = static_cast<int>(res[0]);
    K.height = static_cast<int>(res[1]);
    if (root["camera_model"] && as_string(root["camera_model"], "camera_model", c) != "pinhole")
      throw InputError(c.err("camera_model", "only 'pinhole' is supported"));
    const auto in = as_doubles(require(root, "intrinsics", c), "intrinsics", c, 4);
    K.fu = in[0], K.fv = in[1], K.cu = in[2], K.cv = in[3];
    if (!(K.fu > 0.0 && K.fv > 0.0)) throw InputError(c.err("intrinsics", "focal lengths fu, fv must be positive"));
    if (root["distortion_model"]) {
      const std::string dm = as_string(root["distortion_model"], "distortion_model", c);
      if (dm == "equidistant" || dm == "equi" || dm == "fisheye") {
        K.model = DistortionModel::kEquidistant;
      } else if (dm != "radial-tangential" && dm != "radtan" && dm != "plumb_bob") {
        throw InputError(c.err(
            "distortion_model",
            "expected 'radial-tangential' (radtan, plumb_bob) or 'equidistant' (equi, fisheye), got '" + dm + "'"));
      }
    }
    if (root["distortion_coefficients"]) {
      const auto d = as_doubles(root["distortion_coefficients"], "distortion_coefficients", c, 0);
      const std::string bad = distortion_count_problem(K.model, d.size());
      if (!bad.empty()) throw InputError(c.err("distortion_coefficients", bad));
      for (std::size_t i = 0; i < d.size(); ++i) K.dist[i] = d[i];
    }
    s.camera = K;
  } else if (s.sensor_type == "imu") {
    ImuNoise n;
    n.gyroscope_noise_density = as_double(require(root, "gyroscope_noise_density", c), "gyroscope_noise_density", c);
    n.gyroscope_random_walk = as_double(require(root, "gyroscope_random_walk", c), "gyroscope_random_walk", c);
    n.accelerometer_noise_density =
        as_double(require(root, "accelerometer_noise_density", c), "accelerometer_noise_density", c);
    n.accelerometer_random_walk =
        as_double(require(root, "accelerometer_random_walk", c), "accelerometer_random_walk", c);
    s.imu = n;
  } else if (s.sensor_type == "sonar3d") {
    SonarGeometry g;
    auto opt = [&](const char* k, double* v) {
      if (root[k]) *v = as_double(root[k], k, c);
    };
    opt("fov_horizontal_deg", &g.fov_horizontal_deg);
    opt("fov_vertical_deg", &g.fov_vertical_deg);
    double w = g.width, h = g.height;
    opt("width", &w);
    opt("height", &h);
    // Beams: whole numbers a range image can hold (the Range Image Protocol reader's limits).
    for (const auto& [key, v] : {std::pair<const char*, double>{"width", w}, {"height", h}})
      if (!(v >= 2.0 && v <= 4096.0 && v == std::floor(v)))
        throw InputError(c.err(key, "expected a whole number of beams, 2-4096"));
    g.width = static_cast<int>(w), g.height = static_cast<int>(h);
    if (!(g.fov_horizontal_deg > 0.0 && g.fov_horizontal_deg < 360.0))
      throw InputError(c.err("fov_horizontal_deg", "expected 0-360 degrees"));
    if (!(g.fov_vertical_deg > 0.0 && g.fov_vertical_deg < 180.0))
      throw InputError(c.err("fov_vertical_deg", "expected 0-180 degrees"));
    opt("range_min_m", &g.range_min_m);
    opt("range_max_m", &g.range_max_m);
    if (!(g.range_min_m >= 0.0 && g.range_max_m > g.range_min_m))
      throw InputError(c.err("range_max_m", "expected 0 <= range_min_m < range_max_m"));
    s.sonar = g;
  } else if (s.sensor_type == "pressure") {
    // The density and the surface pressure have no safe default: 997 against 1025 kg/m^3 is a
    // 3 % depth error, and the air pressure varies by 5 kPa (half a metre of water).
    PressureSensorParams q;
    q.noise_pa = as_double(require(root, "noise_pa", c), "noise_pa", c);
    q.fluid_density_kg_m3 = as_double(require(root, "fluid_density_kg_m3", c), "fluid_density_kg_m3", c);
    q.surface_pressure_pa = as_double(require(root, "surface_pressure_pa", c), "surface_pressure_pa", c);
    if (root["gravity_m_s2"]) q.gravity_m_s2 = as_double(root["gravity_m_s2"], "gravity_m_s2", c);
    if (!(q.noise_pa > 0.0)) throw InputError(c.err("noise_pa", "expected a positive sigma [Pa]"));
    if (!(q.fluid_density_kg_m3 >= 500.0 && q.fluid_density_kg_m3 <= 2000.0))
      throw InputError(c.err("fluid_density_kg_m3", "expected 500-2000 kg/m^3 (997 fresh water, 1025 sea water)"));
    if (!(q.surface_pressure_pa > 0.0 && q.surface_pressure_pa < 2e5))
      throw InputError(c.err("surface_pressure_pa", "expected an absolute air pressure, 0-200000 Pa"));
    if (!(q.gravity_m_s2 >= 9.7 && q.gravity_m_s2 <= 9.9))
      throw InputError(c.err("gravity_m_s2", "expected 9.7-9.9 m/s^2"));
    s.pressure = q;
  } else if (s.sensor_type == "dvl") {
    DvlSensorParams q;
    auto opt = [&](const char* k, double* v) {
      if (root[k]) *v = as_double(root[k], k, c);
    };
    opt("beam_angle_deg", &q.beam_angle_deg);
    q.beam_sigma_m_s = as_double(require(root, "beam_sigma_m_s", c), "beam_sigma_m_s", c);
    opt("scale_error", &q.scale_error);
    opt("range_min_m", &q.range_min_m);
    opt("range_max_m", &q.range_max_m);
    if (!(q.beam_angle_deg > 0.0 && q.beam_angle_deg < 60.0))
      throw InputError(c.err("beam_angle_deg", "expected 0-60 degrees from the instrument's axis (22.5 for an A50)"));
    if (!(q.beam_sigma_m_s > 0.0 && q.beam_sigma_m_s < 10.0))
      throw InputError(c.err("beam_sigma_m_s", "expected a positive sigma under 10 m/s"));
    if (!(std::abs(q.scale_error) < 0.5)) throw InputError(c.err("scale_error", "expected a factor error under 0.5"));
    if (!(q.range_min_m >= 0.0 && q.range_max_m > q.range_min_m))
      throw InputError(c.err("range_max_m", "expected 0 <= range_min_m < range_max_m"));
    s.dvl = q;
  }
  return s;
}

std::string matrix4_yaml(const Eigen::Matrix4d& T, int indent) {
  std::ostringstream o;
  const std::string pad(indent, ' ');
  o << std::setprecision(17);
  o << pad << "cols: 4\n" << pad << "rows: 4\n" << pad << "data: [";
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) o << T(r, k) << ((r == 3 && k == 3) ? "]\n" : ", ");
  return o.str();
}

void write_sensor_yaml(const std::string& path, const SensorInfo& s) {
  std::ofstream o(path);
  if (!o) throw InputError(path + ": cannot write file");
  o << std::setprecision(17);
  o << "%YAML:1.0\n";
  o << "sensor_type: " << s.sensor_type << "\n";
  o << "comment: \"" << s.comment << "\"\n";
  o << "T_BS:\n" << matrix4_yaml(s.T_BS.matrix(), 2);
  o << "rate_hz: " << s.rate_hz << "\n";
  if (s.time_offset_ns != 0) o << "time_offset_s: " << ns_to_sec(s.time_offset_ns) << "\n";
  if (s.camera) {
    const auto& K = *s.camera;
    o << "resolution: [" << K.width << ", " << K.height << "]\n";
    o << "camera_model: pinhole\n";
    o << "intrinsics: [" << K.fu << ", " << K.fv << ", " << K.cu << ", " << K.cv << "]\n";
    const bool equi = K.model == DistortionModel::kEquidistant;
    o << "distortion_model: " << (equi ? "equidistant" : "radial-tangential") << "\n";
    o << "distortion_coefficients: [" << K.dist[0] << ", " << K.dist[1] << ", " << K.dist[2] << ", " << K.dist[3];
    if (!equi && K.dist[4] != 0.0) o << ", " << K.dist[4];
    o << "]\n";
  }
  if (s.imu) {
    o << "gyroscope_noise_density: " << s.imu->gyroscope_noise_density << "\n";
    o << "gyroscope_random_walk: " << s.imu->gyroscope_random_walk << "\n";
    o << "accelerometer_noise_density: " << s.imu->accelerometer_noise_density << "\n";
    o << "accelerometer_random_walk: " << s.imu->accelerometer_random_walk << "\n";
  }
  if (s.sonar) {
    const auto& g = *s.sonar;
    o << "fov_horizontal_deg: " << g.fov_horizontal_deg << "\n";
    o << "fov_vertical_deg: " << g.fov_vertical_deg << "\n";
    o << "width: " << g.width << "\n";
    o << "height: " << g.height << "\n";
    o << "range_min_m: " << g.range_min_m << "\n";
    o << "range_max_m: " << g.range_max_m << "\n";
  }
  if (s.pressure) {
    o << "noise_pa: " << s.pressure->noise_pa << "\n";
    o << "fluid_density_kg_m3: " << s.pressure->fluid_density_kg_m3 << "\n";
    o << "surface_pressure_pa: " << s.pressure->surface_pressure_pa << "\n";
    o << "gravity_m_s2: " << s.pressure->gravity_m_s2 << "\n";
  }
  if (s.dvl) {
    o << "beam_angle_deg: " << s.dvl->beam_angle_deg << "\n";
    o << "beam_sigma_m_s: " << s.dvl->beam_sigma_m_s << "\n";
    o << "scale_error: " << s.dvl->scale_error << "\n";
    o << "range_min_m: " << s.dvl->range_min_m << "\n";
    o << "range_max_m: " << s.dvl->range_max_m << "\n";
  }
  if (!o) throw InputError(path + ": write failed");
}

RigCalibration read_rig_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  fs::path base(dir);
  if (fs::exists(base / "mav0")) base /= "mav0";
  if (!fs::exists(base / "imu0" / "sensor.yaml"))
    throw InputError(dir + ": no imu0/sensor.yaml (a rig folder is laid out as a sequence's mav0)");
  RigCalibration rig;
  rig.imu0 = read_sensor_yaml((base / "imu0" / "sensor.yaml").string(), "imu0");
  for (const char* name : {"cam0", "cam1", "sonar0", "depth0", "dvl0"}) {
    const fs::path y = base / name / "sensor.yaml";
    if (!fs::exists(y)) continue;
    SensorInfo info = read_sensor_yaml(y.string(), name);
    if (std::string(name) == "cam0") rig.cam0 = info;
    if (std::string(name) == "cam1") rig.cam1 = info;
    if (std::string(name) == "sonar0") rig.sonar0 = info;
    if (std::string(name) == "depth0") rig.depth0 = info;
    if (std::string(name) == "dvl0") rig.dvl0 = info;
  }
  return rig;
}

}  // namespace viso
