#include "src/identify_report.hpp"

#include <cmath>

#include <fmt/format.h>

#include "src/build_commit.hpp"

namespace nmpc {
namespace {

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json ErrorJson(const PredictionError& e) {
  return {{"rms_p_m", e.rms_p_m}, {"rms_theta_rad", e.rms_theta_rad}};
}

}  // namespace

std::string IdentifyJsonPath(const std::string& output_file) {
  for (const char* ext : {".yaml", ".yml"}) {
    const std::string e = ext;
    if (output_file.size() > e.size() && output_file.compare(output_file.size() - e.size(), e.size(), e) == 0) {
      return output_file.substr(0, output_file.size() - e.size()) + ".json";
    }
  }
  return output_file + ".json";
}

std::string IdentifyTable(const IdentifyResult& r) {
  std::string s = fmt::format("  {:<38} {:>12} {:>12} {:>11} {:>8} {:>8} {:>11}  {}\n", "parameter", "nominal",
                              "estimate", "std", "std %", "change %", "classical", "");
  for (const ParameterEstimate& e : r.parameters) {
    const bool has_std = std::isfinite(e.std_dev);
    const std::string sd = has_std ? fmt::format("{:.4g}", e.std_dev) : std::string("-");
    const std::string classical =
        std::isfinite(e.classical_std_dev) ? fmt::format("{:.4g}", e.classical_std_dev) : std::string("-");
    const std::string rel = has_std && e.estimate != 0.0 ? fmt::format("{:.2f}", 100.0 * e.std_dev / std::abs(e.estimate))
                                                         : std::string("-");
    const std::string change =
        e.nominal != 0.0 ? fmt::format("{:+.2f}", 100.0 * (e.estimate / e.nominal - 1.0)) : std::string("-");
    s += fmt::format("  {:<38} {:>12.6g} {:>12.6g} {:>11} {:>8} {:>8} {:>11}  {}\n", e.key, e.nominal, e.estimate, sd,
                     rel, change, classical, e.determination == Determination::kDetermined ? "" : ToString(e.determination));
  }
  const size_t k = r.parameters.size();
  if (k > 1) {
    s += "  correlation:\n";
    for (size_t i = 0; i < k; ++i) {
      s += fmt::format("    {:<38}", r.parameters[i].key);
      for (size_t j = 0; j < k; ++j) {
        const double c = r.correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
        s += std::isfinite(c) ? fmt::format(" {:+6.3f}", c) : std::string("      -");
      }
      s += "\n";
    }
  }
  bool any_std = false;
  for (const ParameterEstimate& e : r.parameters) any_std = any_std || std::isfinite(e.std_dev);
  if (any_std)
    s += r.cluster_robust
           ? fmt::format("  std: cluster-robust over {} segments; classical: assumes white residuals\n", r.clusters)
           : std::string("  std: classical (too few segments for the cluster-robust covariance)\n");
  if (!r.covariance_note.empty()) s += "  note: " + r.covariance_note + "\n";
  s += fmt::format("  prediction error (RMS over {} segments, {} samples): p {:.4g} -> {:.4g} mm, theta {:.4g} -> {:.4g} mrad\n",
                   r.segments, r.samples, 1e3 * r.before.rms_p_m, 1e3 * r.after.rms_p_m, 1e3 * r.before.rms_theta_rad,
                   1e3 * r.after.rms_theta_rad);
  return s;
}

nlohmann::json IdentifyJson(const IdentifyResult& r, const IdentifyInputs& in) {
  nlohmann::json j;
  j["version"] = NMPC_VERSION;
  j["commit"] = BuildCommit();
  j["runs"] = in.runs;
  j["parameters_file"] = in.parameters_file;
  j["output"] = in.output_file;
  j["model"] = {{"equations",
                 "eq. (17), lumped constants from the parameter file (docs/model.md), with Coulomb friction "
                 "F_c tanh(v / v_s) on the cart and T_c tanh(w / w_s) at the pivot"},
                {"coulomb_smoothing_m_per_s", in.options.smoothing.cart_velocity_m_per_s},
                {"coulomb_smoothing_rad_per_s", in.options.smoothing.pivot_rate_rad_per_s},
                {"integrator", "RK4"},
                {"substeps_per_sample", in.options.substeps},
                {"segment_s", in.options.segment_s}};
  j["segments"] = r.segments;
  j["samples"] = r.samples;
  j["residuals"] = r.residuals;
  j["weights"] = {{"sigma_p_m", r.sigma_p_m}, {"sigma_theta_rad", r.sigma_theta_rad}};
  j["residual_variance_factor"] = r.residual_variance_factor;
  j["covariance"] = {{"std", r.cluster_robust ? "cluster_robust" : "classical"},
                     {"clusters", r.clusters},
                     {"small_sample_factor", r.cluster_robust ? nlohmann::json(r.small_sample_factor)
                                                              : nlohmann::json(nullptr)}};
  j["solver"] = {{"iterations", r.iterations}, {"converged", r.converged}, {"termination", r.termination}};
  nlohmann::json params = nlohmann::json::array();
  nlohmann::json keys = nlohmann::json::array();
  for (const ParameterEstimate& e : r.parameters) {
    keys.push_back(e.key);
    params.push_back({{"key", e.key},
                      {"nominal", e.nominal},
                      {"estimate", e.estimate},
                      {"std", NumberOrNull(e.std_dev)},
                      {"relative_std", NumberOrNull(e.estimate != 0.0 ? e.std_dev / std::abs(e.estimate) : NAN)},
                      {"classical_std", NumberOrNull(e.classical_std_dev)},
                      {"determination", ToString(e.determination)}});
  }
  j["parameters"] = params;
  nlohmann::json matrix = nlohmann::json::array();
  for (Eigen::Index a = 0; a < r.correlation.rows(); ++a) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index b = 0; b < r.correlation.cols(); ++b) row.push_back(NumberOrNull(r.correlation(a, b)));
    matrix.push_back(row);
  }
  j["correlation"] = {{"keys", keys}, {"matrix", matrix}};
  j["prediction_error"] = {{"before", ErrorJson(r.before)}, {"after", ErrorJson(r.after)}};
  j["covariance_note"] = r.covariance_note;
  return j;
}

std::vector<std::string> IdentifyHeader(const IdentifyResult& r, const IdentifyInputs& in) {
  std::vector<std::string> h;
  std::string runs;
  for (const std::string& d : in.runs) runs += " " + d;
  h.push_back(fmt::format("Identified by testbench identify from{}", runs));
  h.push_back(fmt::format("(nominal set {}; report {}).", in.parameters_file, IdentifyJsonPath(in.output_file)));
  for (const ParameterEstimate& e : r.parameters) {
    h.push_back(std::isfinite(e.std_dev)
                    ? fmt::format("  {}: {:.6g} +- {:.3g} (nominal {:.6g})", e.key, e.estimate, e.std_dev, e.nominal)
                    : fmt::format("  {}: not determined by the data, kept at {:.6g}", e.key, e.estimate));
  }
  h.push_back(fmt::format("Prediction error, RMS: p {:.4g} -> {:.4g} mm, theta {:.4g} -> {:.4g} mrad.",
                          1e3 * r.before.rms_p_m, 1e3 * r.after.rms_p_m, 1e3 * r.before.rms_theta_rad,
                          1e3 * r.after.rms_theta_rad));
  h.push_back("");
  return h;
}

}  // namespace nmpc
