#include "viso/estimator/system_config.h"

#include "viso/io/config.h"

namespace viso {

bool is_known_mode(const std::string& mode) { return mode == "viso" || mode == "vio" || mode == "sio" || mode == "dr"; }

SystemConfig load_system_config(const std::string& path) {
  SystemConfig c;
  if (!path.empty()) config::load_yaml_file(path, c);
  const std::string& m = c.run.mode;
  if (!is_known_mode(m))
    throw InputError((path.empty() ? std::string("config") : path) +
                     ": key 'run.mode': expected viso, vio, sio or dr, got '" + m + "'");
  return c;
}

}  // namespace viso
