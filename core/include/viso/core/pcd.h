#pragma once
// PCD (PCL point cloud data, v0.7) reading and writing for sonar scans: fields x y z intensity
// (float32). Reads ascii and binary files with any field order and extra fields; writes binary.
// Kept in core (no PCL) so that the reader does not pull PCL's slow headers into every target.
#include <string>

#include "viso/core/messages.h"

namespace viso {

// Reads points (and intensity when present) into scan->points_So_m / scan->intensity.
// Non-finite points are dropped and counted in *dropped (may be null). Throws InputError naming
// the file for a malformed header, unsupported encoding (binary_compressed) or truncated data.
void read_pcd(const std::string& path, SonarScan* scan, int* dropped = nullptr);

// Writes x y z intensity as binary PCD.
void write_pcd(const std::string& path, const SonarScan& scan);

}  // namespace viso
