#include "viso/tools/eval_report.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "viso/io/csv.h"

namespace fs = std::filesystem;

namespace viso::eval {
namespace {

nlohmann::json stats_json(const ErrorStats& s) {
  return {{"count", s.count}, {"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median},
          {"std", s.std},     {"min", s.min},   {"max", s.max},   {"sse", s.sse}};
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

std::string stats_row(const std::string& method, const std::string& what, const ErrorStats& s) {
  std::string r = "| " + method + " | " + what + " | " + std::to_string(s.count);
  for (double v : {s.rmse, s.mean, s.median, s.std, s.min, s.max}) r += " | " + fmt("%.4f", v);
  return r + " |\n";
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream o(p);
  o << text;
  o.flush();
  if (!o) throw InputError(p.string() + ": cannot write file");
}

}  // namespace

MethodResult evaluate(const Trajectory& ref, const Trajectory& est, const std::string& name, const EvalParams& p) {
  MethodResult m;
  m.name = name;
  m.est_path = est.source;
  m.est_poses = est.size();
  m.ref_poses = ref.size();
  AssociateParams ap;
  ap.max_dt_s = p.max_dt_s;
  ap.est_time_offset_s = p.time_offset_s;
  m.paired = pair_and_align(ref, est, parse_alignment(p.align), ap);
  m.ate = compute_ate(m.paired);
  m.rpe = compute_rpe(m.paired, p.rpe_delta_m);
  m.interval_width = m.paired.has_timestamps ? p.interval_s : static_cast<double>(p.interval_poses);
  m.intervals = compute_interval_stats(m.paired, m.ate, m.interval_width);
  if (!m.paired.cov_est.empty()) m.nees = compute_nees(m.paired);
  for (size_t k = 1; k < m.paired.size(); ++k)
    m.path_length_m += (m.paired.T_est[k].p - m.paired.T_est[k - 1].p).norm();
  return m;
}

std::string format_table(const std::vector<SequenceReport>& sequences) {
  std::vector<std::string> methods;  // in order of first appearance
  std::set<std::string> seen;
  for (const auto& s : sequences)
    for (const auto& m : s.methods)
      if (seen.insert(m.name).second) methods.push_back(m.name);
  std::string head = "| method |", rule = "|---|";
  for (const auto& s : sequences) {
    head += " " + s.sequence + " trans. RMSE (m) | " + s.sequence + " rot. RMSE (deg) |";
    rule += "---:|---:|";
  }
  std::string out = head + "\n" + rule + "\n";
  for (const auto& name : methods) {
    out += "| " + name + " |";
    for (const auto& s : sequences) {
      const MethodResult* found = nullptr;
      for (const auto& m : s.methods)
        if (m.name == name) found = &m;
      out += found ? " " + fmt("%.3f", found->ate.trans.rmse) + " | " + fmt("%.2f", found->ate.rot.rmse) + " |"
                   : " - | - |";
    }
    out += "\n";
  }
  return out;
}

nlohmann::json to_json(const MethodResult& m, bool with_series) {
  nlohmann::json j;
  j["name"] = m.name;
  j["estimate"] = m.est_path;
  j["estimate_poses"] = m.est_poses;
  j["reference_poses"] = m.ref_poses;
  j["matched_poses"] = m.paired.size();
  j["path_length_m"] = m.path_length_m;
  const Sim3& A = m.paired.T_ref_est;
  j["alignment"] = {
      {"kind", alignment_name(m.paired.alignment)},
      {"by_orientation", m.paired.by_orientation},
      {"scale", A.s},
      {"R_ref_est",
       {A.R(0, 0), A.R(0, 1), A.R(0, 2), A.R(1, 0), A.R(1, 1), A.R(1, 2), A.R(2, 0), A.R(2, 1), A.R(2, 2)}},
      {"t_ref_est_m", {A.t.x(), A.t.y(), A.t.z()}}};
  j["ate"] = {{"translation_m", stats_json(m.ate.trans)}, {"rotation_deg", stats_json(m.ate.rot)}};
  j["rpe"] = {{"delta_m", m.rpe.delta_m},
              {"pairs", m.rpe.pairs.size()},
              {"translation_m", stats_json(m.rpe.trans)},
              {"rotation_deg", stats_json(m.rpe.rot)}};
  nlohmann::json iv = nlohmann::json::array();
  for (const auto& s : m.intervals)
    iv.push_back(
        {{"t0", s.t0}, {"t1", s.t1}, {"translation_m", stats_json(s.trans)}, {"rotation_deg", stats_json(s.rot)}});
  j["interval_width"] = m.interval_width;
  j["interval_unit"] = m.paired.has_timestamps ? "s" : "poses";
  j["intervals"] = iv;
  if (m.nees) {
    const NeesResult& n = *m.nees;
    j["nees"] = {{"pairs", n.nees_pose.size()},   {"rejected", n.rejected},      {"mean_pose_6dof", n.mean_pose},
                 {"mean_rot_3dof", n.mean_rot},   {"mean_pos_3dof", n.mean_pos}, {"inside95_pose", n.inside95_pose},
                 {"inside95_pos", n.inside95_pos}};
  }
  if (with_series) {
    j["ate_translation_m"] = m.ate.trans_m;
    j["ate_rotation_deg"] = m.ate.rot_deg;
  }
  return j;
}

nlohmann::json to_json(const SequenceReport& s) {
  nlohmann::json j;
  j["sequence"] = s.sequence;
  j["reference"] = s.ref_path;
  j["params"] = {{"align", s.params.align},
                 {"max_dt_s", s.params.max_dt_s},
                 {"time_offset_s", s.params.time_offset_s},
                 {"rpe_delta_m", s.params.rpe_delta_m},
                 {"interval_s", s.params.interval_s},
                 {"interval_poses", s.params.interval_poses}};
  j["methods"] = nlohmann::json::array();
  for (const auto& m : s.methods) j["methods"].push_back(to_json(m));
  j["warnings"] = s.warnings;
  return j;
}

std::string format_markdown_section(const SequenceReport& s, const std::string& heading) {
  std::ostringstream md;
  md << heading << " " << s.sequence << "\n\n";
  md << "Reference `" << s.ref_path << "`; alignment " << s.params.align << ", association max dt " << s.params.max_dt_s
     << " s, RPE delta " << s.params.rpe_delta_m << " m along the estimate's path.\n\n";
  md << "| method | metric | n | rmse | mean | median | std | min | max "
        "|\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& m : s.methods) {
    md << stats_row(m.name, "ATE trans. (m)", m.ate.trans) << stats_row(m.name, "ATE rot. (deg)", m.ate.rot)
       << stats_row(m.name, "RPE trans. (m)", m.rpe.trans) << stats_row(m.name, "RPE rot. (deg)", m.rpe.rot);
  }
  md << "\n";
  for (const auto& m : s.methods) {
    md << "- " << m.name << ": `" << m.est_path << "`, " << m.paired.size() << " of " << m.est_poses
       << " poses matched, path " << fmt("%.1f", m.path_length_m) << " m, alignment scale "
       << fmt("%.4f", m.paired.T_ref_est.s) << ", " << m.rpe.pairs.size() << " RPE pairs";
    if (m.paired.by_orientation)
      md << "; the reference moves too little for a rotation from positions, so the alignment's rotation "
            "comes from the orientations";
    if (m.nees)
      md << "; NEES mean " << fmt("%.2f", m.nees->mean_pose) << " (6 DoF, expected 6), position "
         << fmt("%.2f", m.nees->mean_pos) << " (expected 3), " << fmt("%.0f", 100 * m.nees->inside95_pose)
         << "% inside the 95% bound";
    md << "\n";
  }
  for (const auto& w : s.warnings) md << "- warning: " << w << "\n";
  md << "\n";
  return md.str();
}

void write_report(const std::string& out_dir, const std::vector<SequenceReport>& sequences,
                  const std::vector<std::string>& plots, const std::string& plot_note) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir + ": cannot create folder (" + ec.message() + ")");
  nlohmann::json j;
  j["tool"] = "viso eval";
  j["table"] = "translation RMSE (m) and rotation RMSE (deg) of the ATE after alignment";
  j["sequences"] = nlohmann::json::array();
  for (const auto& s : sequences) j["sequences"].push_back(to_json(s));
  j["plots"] = plots;
  if (!plot_note.empty()) j["plot_note"] = plot_note;
  write_file(fs::path(out_dir) / "report.json", j.dump(2) + "\n");

  std::ostringstream md;
  md << "# Trajectory evaluation\n\n";
  md << "Absolute trajectory error (ATE) after alignment: translation RMSE (m) and rotation RMSE (deg).\n\n";
  md << format_table(sequences) << "\n";
  for (const auto& s : sequences) md << format_markdown_section(s);
  md << "## Plots\n\n";
  if (plots.empty()) md << (plot_note.empty() ? "No plots were drawn." : plot_note) << "\n";
  for (const auto& p : plots) md << "![" << fs::path(p).stem().string() << "](" << p << ")\n\n";
  write_file(fs::path(out_dir) / "report.md", md.str());
}

PlotOutcome write_evaluation(const std::string& out_dir, const std::vector<SequenceReport>& sequences, bool plots) {
  write_plot_data(out_dir, sequences);
  PlotOutcome r;
  if (plots) {
    r = run_plot_script(find_plot_script(), out_dir);
  } else {
    r.message = "plots were not requested";
  }
  write_report(out_dir, sequences, r.files, r.ok ? std::string() : "No plots: " + r.message + ".");
  return r;
}

}  // namespace viso::eval
