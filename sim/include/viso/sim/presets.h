#pragma once
// Named simulator presets: tank_normal, tank_dark, tank_turbid, tank_blackout, lake.
#include <string>
#include <vector>

#include "viso/sim/sim_config.h"

namespace viso::sim {

std::vector<std::string> preset_names();
// The preset's configuration; throws std::invalid_argument for an unknown name (lists the known).
SimConfig make_preset(const std::string& name);

}  // namespace viso::sim
