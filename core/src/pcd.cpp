#include "viso/core/pcd.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "viso/core/csv.h"

namespace viso {

void read_pcd(const std::string& path, SonarScan* scan, int* dropped) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  long long points = -1;
  std::string data_kind, line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    std::string tok;
    if (key == "FIELDS") while (ls >> tok) fields.push_back(tok);
    else if (key == "SIZE") while (ls >> tok) sizes.push_back(std::atoi(tok.c_str()));
    else if (key == "TYPE") while (ls >> tok) types.push_back(tok[0]);
    else if (key == "COUNT") while (ls >> tok) counts.push_back(std::atoi(tok.c_str()));
    else if (key == "POINTS") ls >> points;
    else if (key == "DATA") {
      ls >> data_kind;
      break;
    }
  }
  const std::string where = path + ":" + std::to_string(line_no) + ": ";
  if (data_kind.empty()) throw InputError(path + ": PCD header has no DATA line (truncated?)");
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size())
    throw InputError(where + "PCD header FIELDS/SIZE/TYPE disagree");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (counts.size() != fields.size()) throw InputError(where + "PCD header COUNT disagrees with FIELDS");
  if (points < 0) throw InputError(where + "PCD header has no POINTS");
  int ix = -1, iy = -1, iz = -1, ii = -1;
  std::vector<size_t> offset(fields.size());
  size_t stride = 0;
  for (size_t f = 0; f < fields.size(); ++f) {
    offset[f] = stride;
    stride += static_cast<size_t>(sizes[f]) * counts[f];
    if (fields[f] == "x") ix = static_cast<int>(f);
    if (fields[f] == "y") iy = static_cast<int>(f);
    if (fields[f] == "z") iz = static_cast<int>(f);
    if (fields[f] == "intensity") ii = static_cast<int>(f);
  }
  if (ix < 0 || iy < 0 || iz < 0) throw InputError(where + "PCD has no x y z fields");
  for (int f : {ix, iy, iz})
    if (types[f] != 'F' || sizes[f] != 4) throw InputError(where + "x y z must be float32");
  scan->points_So_m.clear();
  scan->intensity.clear();
  scan->points_So_m.reserve(points);
  scan->intensity.reserve(points);
  int bad = 0;
  auto push = [&](float x, float y, float z, float inten) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      ++bad;
      return;
    }
    scan->points_So_m.emplace_back(x, y, z);
    scan->intensity.push_back(std::isfinite(inten) ? inten : 0.f);
  };
  if (data_kind == "ascii") {
    for (long long k = 0; k < points; ++k) {
      if (!std::getline(in, line))
        throw InputError(path + ": truncated: " + std::to_string(k) + " of " + std::to_string(points) + " points");
      std::istringstream ls(line);
      std::vector<double> vals;
      double v;
      std::string tok;
      while (ls >> tok) vals.push_back(std::strtod(tok.c_str(), nullptr));
      // Only count==1 fields are supported in ascii for the fields we read.
      if (vals.size() < fields.size())
        throw InputError(path + ":" + std::to_string(line_no + 1 + k) + ": expected " +
                         std::to_string(fields.size()) + " values");
      (void)v;
      push(static_cast<float>(vals[ix]), static_cast<float>(vals[iy]), static_cast<float>(vals[iz]),
           ii >= 0 ? static_cast<float>(vals[ii]) : 0.f);
    }
  } else if (data_kind == "binary") {
    std::vector<char> buf(stride * static_cast<size_t>(points));
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (static_cast<size_t>(in.gcount()) != buf.size())
      throw InputError(path + ": truncated binary data: " + std::to_string(in.gcount()) + " of " +
                       std::to_string(buf.size()) + " bytes");
    auto get = [&](size_t k, int f) -> float {
      const char* p = buf.data() + k * stride + offset[f];
      if (types[f] == 'F' && sizes[f] == 4) { float x; std::memcpy(&x, p, 4); return x; }
      if (types[f] == 'F' && sizes[f] == 8) { double x; std::memcpy(&x, p, 8); return static_cast<float>(x); }
      if (types[f] == 'U' && sizes[f] == 1) return static_cast<float>(*reinterpret_cast<const unsigned char*>(p));
      if (types[f] == 'U' && sizes[f] == 2) { uint16_t x; std::memcpy(&x, p, 2); return x; }
      if (types[f] == 'U' && sizes[f] == 4) { uint32_t x; std::memcpy(&x, p, 4); return static_cast<float>(x); }
      return 0.f;
    };
    for (long long k = 0; k < points; ++k)
      push(get(k, ix), get(k, iy), get(k, iz), ii >= 0 ? get(k, ii) : 0.f);
  } else {
    throw InputError(where + "unsupported PCD DATA '" + data_kind + "' (ascii and binary are read)");
  }
  if (dropped) *dropped = bad;
}

void write_pcd(const std::string& path, const SonarScan& scan) {
  std::ofstream o(path, std::ios::binary);
  if (!o) throw InputError(path + ": cannot write file");
  const size_t n = scan.points_So_m.size();
  o << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity\n"
       "SIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH "
    << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA binary\n";
  std::vector<float> buf(4 * n);
  for (size_t k = 0; k < n; ++k) {
    buf[4 * k + 0] = scan.points_So_m[k].x();
    buf[4 * k + 1] = scan.points_So_m[k].y();
    buf[4 * k + 2] = scan.points_So_m[k].z();
    buf[4 * k + 3] = k < scan.intensity.size() ? scan.intensity[k] : 0.f;
  }
  o.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size() * 4));
  if (!o) throw InputError(path + ": write failed");
}

}  // namespace viso
