#include "viso/tools/config_args.h"

#include "viso/io/config.h"

namespace viso::cli {

void add_config_options(CLI::App* cmd, ConfigArgs* args) {
  cmd->add_option("--config", args->file, "YAML config over the defaults (see config/default.yaml)");
  cmd->add_option("--set", args->sets,
                  "override one config value, section.key=value (e.g. sonar.point_to_plane=false); "
                  "repeatable, applied after --config")
      ->allow_extra_args(false);
}

SystemConfig load_config(const ConfigArgs& args) {
  SystemConfig c = load_system_config(args.file);
  for (const std::string& s : args.sets) config::apply_override(s, c);
  if (!args.sets.empty() && !is_known_mode(c.run.mode))
    throw InputError("--set: key 'run.mode': expected viso, vio, sio or dr, got '" + c.run.mode + "'");
  return c;
}

}  // namespace viso::cli
