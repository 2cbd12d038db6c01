#include "viso/tools/system_config.h"

#include "viso/core/config.h"

namespace viso {

SystemConfig load_system_config(const std::string& path) {
  SystemConfig c;
  if (!path.empty()) config::load_yaml_file(path, c);
  const std::string& m = c.run.mode;
  if (m != "viso" && m != "vio" && m != "sio")
    throw InputError((path.empty() ? std::string("config") : path) + ": key 'run.mode': expected viso, vio or sio, got '" + m + "'");
  return c;
}

}  // namespace viso
