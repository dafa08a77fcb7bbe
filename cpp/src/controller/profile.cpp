#include "curvetrack/controller/profile.hpp"

#include <cmath>
#include <filesystem>
#include <string>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "curvetrack/error.hpp"

namespace curvetrack::controller {

namespace {

double number(const YAML::Node& parent, const char* key, double fallback, const std::string& file,
              const std::string& section) {
  const YAML::Node v = parent[key];
  if (!v) return fallback;
  try {
    return v.as<double>();
  } catch (const YAML::Exception&) {
    throw RobotModelError(file + ": " + section + "." + key + " must be a number");
  }
}

Vector6d vector6(const YAML::Node& parent, const char* key, const Vector6d& fallback, const std::string& file,
                 const std::string& section) {
  const YAML::Node v = parent[key];
  if (!v) return fallback;
  if (v.IsScalar()) return Vector6d::Constant(number(parent, key, 0.0, file, section));
  if (!v.IsSequence() || v.size() != 6)
    throw RobotModelError(file + ": " + section + "." + key + " must be a number or a list of 6 numbers");
  Vector6d out;
  for (int j = 0; j < 6; ++j) {
    try {
      out[j] = v[j].as<double>();
    } catch (const YAML::Exception&) {
      throw RobotModelError(file + ": " + section + "." + key + "[" + std::to_string(j) + "] must be a number");
    }
  }
  return out;
}

}  // namespace

ControllerProfile ControllerProfile::defaults(ControllerVendor vendor) {
  ControllerProfile p;
  p.vendor = vendor;
  if (vendor == ControllerVendor::Abb) {
    p.name = "abb_irc5";
    p.sample_period_s = 0.004;
  } else {
    p.name = "fanuc_r30ib";
    p.sample_period_s = 0.008;
  }
  return p;
}

void ControllerProfile::check() const {
  auto positive = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidInputError(std::string("controller profile: ") + what + " must be > 0");
  };
  auto nonneg = [](double v, const char* what) {
    if (!(v >= 0) || !std::isfinite(v)) throw InvalidInputError(std::string("controller profile: ") + what + " must be >= 0");
  };
  positive(sample_period_s, "sample_period_s");
  positive(log_clock_factor, "log_clock_factor");
  nonneg(ramp_time_s, "ramp_time_s");
  nonneg(ramp_time_per_speed_s, "ramp_time_per_speed_s");
  if (!(ramp_time_s + ramp_time_per_speed_s > 0)) throw InvalidInputError("controller profile: ramp durations must not be zero");
  positive(brake_time_factor, "brake_time_factor");
  nonneg(rest_ramp_extra_s, "rest_ramp_extra_s");
  nonneg(dip_ramp_time_per_speed_s, "dip_ramp_time_per_speed_s");
  nonneg(dip_ramp_speed_cap_mm_s, "dip_ramp_speed_cap_mm_s");
  nonneg(ramp_joint_acceleration_scale, "ramp_joint_acceleration_scale");
  positive(max_mean_acceleration_mm_s2, "max_mean_acceleration_mm_s2");
  positive(max_normal_acceleration_mm_s2, "max_normal_acceleration_mm_s2");
  nonneg(fine_pass_speed_fraction, "fine_pass_speed_fraction");
  positive(fine_pass_speed_min_mm_s, "fine_pass_speed_min_mm_s");
  positive(joint_velocity_scale, "joint_velocity_scale");
  positive(joint_acceleration_scale, "joint_acceleration_scale");
  positive(blend_start_factor, "blend_start_factor");
  nonneg(corner_min_time_s, "corner_min_time_s");
  nonneg(corner_turn_speed_mm_s, "corner_turn_speed_mm_s");
  nonneg(corner_turn_exponent, "corner_turn_exponent");
  positive(corner_turn_angle_exponent, "corner_turn_angle_exponent");
  nonneg(orientation_turn_rate_deg_s, "orientation_turn_rate_deg_s");
  nonneg(orientation_turn_rate_per_mm_deg_s, "orientation_turn_rate_per_mm_deg_s");
  if (!(zone_segment_fraction > 0 && zone_segment_fraction <= 0.5))
    throw InvalidInputError("controller profile: zone_segment_fraction must be in (0, 0.5]");
  nonneg(cnt_blend_time_s, "cnt_blend_time_s");
  if (!(servo_coupling_window_s >= 0 && servo_coupling_window_s <= 1.0))
    throw InvalidInputError("controller profile: servo.coupling_window_s must be in [0, 1] s");
  nonneg(cnt_speed_exponent, "cnt_speed_exponent");
  nonneg(servo_swing_inertia_radius_mm, "servo.swing_inertia_radius_mm");
  if (!(servo_arc_compliance_s2 >= 0 && servo_arc_compliance_s2 <= 0.01))
    throw InvalidInputError("controller profile: servo.arc_compliance_s2 must be in [0, 0.01] s^2");
  if (!(servo_tangential_speed_softening >= 0 && servo_tangential_speed_softening <= 100))
    throw InvalidInputError("controller profile: servo.tangential_speed_softening must be in [0, 100]");
  if (!(servo_tangential_softening_exponent > 0 && servo_tangential_softening_exponent <= 6))
    throw InvalidInputError("controller profile: servo.tangential_softening_exponent must be in (0, 6]");
  if (!(servo_tangential_softening_window_s >= 0 && servo_tangential_softening_window_s <= 1))
    throw InvalidInputError("controller profile: servo.tangential_softening_window_s must be in [0, 1] s");
  if (!(servo_along_path_lead_share >= 0 && servo_along_path_lead_share <= 1))
    throw InvalidInputError("controller profile: servo.along_path_lead_share must be in [0, 1]");
  if (!(servo_arc_speed_exponent >= 0 && servo_arc_speed_exponent <= 4))
    throw InvalidInputError("controller profile: servo.arc_speed_exponent must be in [0, 4]");
  if (!(servo_arc_binormal_compliance_s2 >= -0.01 && servo_arc_binormal_compliance_s2 <= 0.01))
    throw InvalidInputError("controller profile: servo.arc_binormal_compliance_s2 must be in [-0.01, 0.01] s^2");
  if (!(servo_curvature_smoothing_s >= 0 && servo_curvature_smoothing_s <= 0.1))
    throw InvalidInputError("controller profile: servo.curvature_smoothing_s must be in [0, 0.1] s");
  if (servo_curvature_smoothing_s > 0 && !servo_tangential_compliance_s2)
    throw InvalidInputError(
        "controller profile: servo.curvature_smoothing_s needs servo.tangential_compliance_s2 (it smooths the "
        "curvature part, which exists only where the acceleration is split)");
  for (int j = 0; j < 6; ++j) {
    if (!(servo_compliance_s2[j] >= 0 && servo_compliance_s2[j] <= 0.1))
      throw InvalidInputError("controller profile: servo.compliance_s2 must be in [0, 0.1] s^2");
    if (servo_tangential_compliance_s2 &&
        !((*servo_tangential_compliance_s2)[j] >= 0 && (*servo_tangential_compliance_s2)[j] <= 0.1))
      throw InvalidInputError("controller profile: servo.tangential_compliance_s2 must be in [0, 0.1] s^2");
    if (servo_compliance_matrix_s2)
      for (int k = 0; k < 6; ++k) {
        const double c = (*servo_compliance_matrix_s2)(j, k);
        if (!(std::abs(c) <= 0.1))
          throw InvalidInputError("controller profile: servo.compliance_matrix_s2 entries must be finite and in [-0.1, 0.1] s^2 (row " +
                                  std::to_string(j + 1) + ", column " + std::to_string(k + 1) + ")");
        if (std::abs(c - (*servo_compliance_matrix_s2)(k, j)) > 1e-12 + 1e-9 * std::abs(c))
          throw InvalidInputError("controller profile: servo.compliance_matrix_s2 must be symmetric (row " +
                                  std::to_string(j + 1) + ", column " + std::to_string(k + 1) + ")");
      }
    if (!(servo_delay_s[j] >= 0 && servo_delay_s[j] <= 1.0))
      throw InvalidInputError("controller profile: servo.delay_s must be in [0, 1] s");
    if (!(servo_natural_frequency_rad_s[j] >= 0 && servo_natural_frequency_rad_s[j] <= 2000.0))
      throw InvalidInputError("controller profile: servo.natural_frequency_rad_s must be in [0, 2000] (0 = ideal)");
    if (servo_natural_frequency_rad_s[j] > 0 && !(servo_damping[j] >= 0.3 && servo_damping[j] <= 10.0))
      throw InvalidInputError("controller profile: servo.damping must be in [0.3, 10]");
  }
  if (servo_arm_compliance) {
    const ArmCompliance& a = *servo_arm_compliance;
    auto bounded = [](double c, const std::string& what) {
      if (!(std::abs(c) <= 0.1))
        throw InvalidInputError("controller profile: servo.arm_compliance_s2." + what + " must be finite and in [-0.1, 0.1] s^2");
    };
    for (int i = 0; i < 5; ++i) bounded(a.j1[i], "j1 (entry " + std::to_string(i + 1) + ")");
    const std::pair<const Eigen::Matrix2d*, const char*> blocks[] = {{&a.j23, "j23"}, {&a.j23_cos_q3, "j23_cos_q3"}, {&a.j23_sin_q3, "j23_sin_q3"}};
    for (const auto& [m, name] : blocks)
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c)
          bounded((*m)(r, c), std::string(name) + " (row " + std::to_string(r + 1) + ", column " + std::to_string(c + 1) + ")");
    bounded(a.wrist, "wrist");
    const std::pair<const std::array<double, 2>*, const char*> ranges[] = {{&a.q2_range_rad, "q2_range_rad"}, {&a.q3_range_rad, "q3_range_rad"}};
    for (const auto& [rg, name] : ranges)
      if (!(std::isfinite((*rg)[0]) && std::isfinite((*rg)[1]) && (*rg)[0] <= (*rg)[1]))
        throw InvalidInputError(std::string("controller profile: servo.arm_compliance_s2.") + name + " must be two finite angles, low <= high (rad)");
  }
}

ControllerProfile ControllerProfile::load(const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw RobotModelError(file + ": cannot read the controller profile");
  } catch (const YAML::Exception& e) {
    throw RobotModelError(file + ": malformed YAML (" + std::string(e.what()) + ")");
  }
  const YAML::Node vendor = root["vendor"];
  if (!vendor) throw RobotModelError(file + ": missing key 'vendor' (ABB or FANUC)");
  const std::string vs = vendor.as<std::string>();
  ControllerVendor v;
  if (vs == "ABB" || vs == "abb") v = ControllerVendor::Abb;
  else if (vs == "FANUC" || vs == "fanuc") v = ControllerVendor::Fanuc;
  else throw RobotModelError(file + ": vendor must be ABB or FANUC, not '" + vs + "'");
  ControllerProfile p = defaults(v);
  p.source = file;
  if (root["name"]) p.name = root["name"].as<std::string>();
  if (root["fitted"]) p.fitted_note = root["fitted"].as<std::string>();
  const YAML::Node empty;
  auto section = [&](const char* k) { return root[k] ? root[k] : empty; };
  const YAML::Node smp = section("sampling");
  p.sample_period_s = number(smp, "log_period_s", p.sample_period_s, file, "sampling");
  p.log_clock_factor = number(smp, "log_clock_factor", p.log_clock_factor, file, "sampling");
  const YAML::Node tl = section("time_law");
  p.ramp_time_s = number(tl, "ramp_time_s", p.ramp_time_s, file, "time_law");
  p.ramp_time_per_speed_s = number(tl, "ramp_time_per_speed_s", p.ramp_time_per_speed_s, file, "time_law");
  p.brake_time_factor = number(tl, "brake_time_factor", p.brake_time_factor, file, "time_law");
  auto flag = [&](const YAML::Node& parent, const char* key, bool fallback, const char* section) {
    const YAML::Node v = parent[key];
    if (!v) return fallback;
    try {
      return v.as<bool>();
    } catch (const YAML::Exception&) {
      throw RobotModelError(file + ": " + section + "." + key + " must be true or false");
    }
  };
  p.ramp_by_speed_change = flag(tl, "ramp_by_speed_change", p.ramp_by_speed_change, "time_law");
  p.brake_only_to_stop = flag(tl, "brake_only_to_stop", p.brake_only_to_stop, "time_law");
  p.ramp_truncation = flag(tl, "ramp_truncation", p.ramp_truncation, "time_law");
  p.rest_ramp_extra_s = number(tl, "rest_ramp_extra_s", p.rest_ramp_extra_s, file, "time_law");
  p.dip_ramp_time_per_speed_s = number(tl, "dip_ramp_time_per_speed_s", p.dip_ramp_time_per_speed_s, file, "time_law");
  p.dip_ramp_speed_cap_mm_s = number(tl, "dip_ramp_speed_cap_mm_s", p.dip_ramp_speed_cap_mm_s, file, "time_law");
  p.ramp_joint_acceleration_scale =
      number(tl, "ramp_joint_acceleration_scale", p.ramp_joint_acceleration_scale, file, "time_law");
  p.max_mean_acceleration_mm_s2 = number(tl, "max_mean_acceleration_mm_s2", p.max_mean_acceleration_mm_s2, file, "time_law");
  p.max_normal_acceleration_mm_s2 = number(tl, "max_normal_acceleration_mm_s2", p.max_normal_acceleration_mm_s2, file, "time_law");
  p.fine_pass_speed_fraction = number(tl, "fine_pass_speed_fraction", p.fine_pass_speed_fraction, file, "time_law");
  p.fine_pass_speed_min_mm_s = number(tl, "fine_pass_speed_min_mm_s", p.fine_pass_speed_min_mm_s, file, "time_law");
  p.joint_velocity_scale = number(tl, "joint_velocity_scale", p.joint_velocity_scale, file, "time_law");
  p.joint_acceleration_scale = number(tl, "joint_acceleration_scale", p.joint_acceleration_scale, file, "time_law");
  const YAML::Node bl = section("blend");
  p.blend_start_factor = number(bl, "start_factor", p.blend_start_factor, file, "blend");
  p.blend_linear_weight = number(bl, "linear_weight", p.blend_linear_weight, file, "blend");
  p.corner_min_time_s = number(bl, "corner_min_time_s", p.corner_min_time_s, file, "blend");
  p.corner_turn_speed_mm_s = number(bl, "corner_turn_speed_mm_s", p.corner_turn_speed_mm_s, file, "blend");
  p.corner_turn_exponent = number(bl, "corner_turn_exponent", p.corner_turn_exponent, file, "blend");
  p.corner_turn_angle_exponent = number(bl, "corner_turn_angle_exponent", p.corner_turn_angle_exponent, file, "blend");
  p.orientation_turn_rate_deg_s = number(bl, "orientation_turn_rate_deg_s", p.orientation_turn_rate_deg_s, file, "blend");
  p.orientation_turn_rate_per_mm_deg_s =
      number(bl, "orientation_turn_rate_per_mm_deg_s", p.orientation_turn_rate_per_mm_deg_s, file, "blend");
  p.zone_segment_fraction = number(bl, "zone_segment_fraction", p.zone_segment_fraction, file, "blend");
  if (bl["circle_path_frame"]) p.circle_path_frame = bl["circle_path_frame"].as<bool>();
  p.cnt_blend_time_s = number(bl, "cnt_blend_time_s", p.cnt_blend_time_s, file, "blend");
  p.cnt_speed_exponent = number(bl, "cnt_speed_exponent", p.cnt_speed_exponent, file, "blend");
  const YAML::Node sv = section("servo");
  if (sv["model"]) {
    const std::string m = sv["model"].as<std::string>();
    if (m == "lowpass") p.servo_model = ServoModel::LowPass;
    else if (m == "deflection") p.servo_model = ServoModel::Deflection;
    else throw RobotModelError(file + ": servo.model must be 'lowpass' or 'deflection', not '" + m + "'");
  }
  p.servo_compliance_s2 = vector6(sv, "compliance_s2", p.servo_compliance_s2, file, "servo");
  if (sv["tangential_compliance_s2"])
    p.servo_tangential_compliance_s2 = vector6(sv, "tangential_compliance_s2", p.servo_compliance_s2, file, "servo");
  if (const YAML::Node m = sv["compliance_matrix_s2"]) {
    // Six rows of six numbers.
    Matrix6d c;
    if (!m.IsSequence() || m.size() != 6)
      throw RobotModelError(file + ": servo.compliance_matrix_s2 must be 6 rows of 6 numbers (s^2)");
    for (int j = 0; j < 6; ++j) {
      const YAML::Node row = m[j];
      if (!row.IsSequence() || row.size() != 6)
        throw RobotModelError(file + ": servo.compliance_matrix_s2 row " + std::to_string(j + 1) + " must be 6 numbers");
      for (int k = 0; k < 6; ++k) {
        try {
          c(j, k) = row[k].as<double>();
        } catch (const YAML::Exception&) {
          throw RobotModelError(file + ": servo.compliance_matrix_s2 row " + std::to_string(j + 1) + ", column " +
                                std::to_string(k + 1) + " must be a number");
        }
      }
    }
    p.servo_compliance_matrix_s2 = c;
  }
  p.servo_tangential_speed_softening =
      number(sv, "tangential_speed_softening", p.servo_tangential_speed_softening, file, "servo");
  p.servo_tangential_softening_exponent =
      number(sv, "tangential_softening_exponent", p.servo_tangential_softening_exponent, file, "servo");
  p.servo_tangential_softening_window_s =
      number(sv, "tangential_softening_window_s", p.servo_tangential_softening_window_s, file, "servo");
  p.servo_coupling_window_s = number(sv, "coupling_window_s", p.servo_coupling_window_s, file, "servo");
  p.servo_arc_compliance_s2 = number(sv, "arc_compliance_s2", p.servo_arc_compliance_s2, file, "servo");
  p.servo_arc_speed_exponent = number(sv, "arc_speed_exponent", p.servo_arc_speed_exponent, file, "servo");
  p.servo_arc_binormal_compliance_s2 =
      number(sv, "arc_binormal_compliance_s2", p.servo_arc_binormal_compliance_s2, file, "servo");
  p.servo_curvature_smoothing_s = number(sv, "curvature_smoothing_s", p.servo_curvature_smoothing_s, file, "servo");
  p.servo_swing_inertia_radius_mm = number(sv, "swing_inertia_radius_mm", p.servo_swing_inertia_radius_mm, file, "servo");
  p.servo_along_path_lead_share =
      number(sv, "along_path_lead_share", p.servo_along_path_lead_share, file, "servo");
  if (const YAML::Node a = sv["arm_compliance_s2"]) {
    // j1: 5 numbers; j23, j23_cos_q3, j23_sin_q3: 2 rows of 2 numbers; wrist: a number (all s^2).
    const std::string where = file + ": servo.arm_compliance_s2";
    if (!a.IsMap()) throw RobotModelError(where + " must be a map with keys j1, j23, j23_cos_q3, j23_sin_q3, wrist");
    auto num = [&](const YAML::Node& v, const std::string& what) {
      try {
        return v.as<double>();
      } catch (const YAML::Exception&) {
        throw RobotModelError(where + "." + what + " must be a number");
      }
    };
    ArmCompliance c;
    if (const YAML::Node j1 = a["j1"]) {
      if (!j1.IsSequence() || j1.size() != 5) throw RobotModelError(where + ".j1 must be 5 numbers (s^2)");
      for (int i = 0; i < 5; ++i) c.j1[i] = num(j1[i], "j1 entry " + std::to_string(i + 1));
    }
    const std::pair<Eigen::Matrix2d*, const char*> blocks[] = {{&c.j23, "j23"}, {&c.j23_cos_q3, "j23_cos_q3"}, {&c.j23_sin_q3, "j23_sin_q3"}};
    for (const auto& [m, name] : blocks) {
      const YAML::Node b = a[name];
      if (!b) continue;
      if (!b.IsSequence() || b.size() != 2) throw RobotModelError(where + "." + name + " must be 2 rows of 2 numbers (s^2)");
      for (int r = 0; r < 2; ++r) {
        if (!b[r].IsSequence() || b[r].size() != 2)
          throw RobotModelError(where + "." + name + " row " + std::to_string(r + 1) + " must be 2 numbers");
        for (int k = 0; k < 2; ++k)
          (*m)(r, k) = num(b[r][k], std::string(name) + " row " + std::to_string(r + 1) + ", column " + std::to_string(k + 1));
      }
    }
    if (a["wrist"]) c.wrist = num(a["wrist"], "wrist");
    const std::pair<std::array<double, 2>*, const char*> ranges[] = {{&c.q2_range_rad, "q2_range_rad"}, {&c.q3_range_rad, "q3_range_rad"}};
    for (const auto& [rg, name] : ranges) {
      const YAML::Node b = a[name];
      if (!b) continue;
      if (!b.IsSequence() || b.size() != 2) throw RobotModelError(where + "." + name + " must be 2 numbers [low, high] (rad)");
      for (int k = 0; k < 2; ++k) (*rg)[k] = num(b[k], std::string(name) + " entry " + std::to_string(k + 1));
    }
    for (const auto& kv : a) {
      const std::string k = kv.first.as<std::string>();
      if (k != "j1" && k != "j23" && k != "j23_cos_q3" && k != "j23_sin_q3" && k != "wrist" && k != "q2_range_rad" && k != "q3_range_rad")
        throw RobotModelError(where + ": unknown key '" + k + "' (j1, j23, j23_cos_q3, j23_sin_q3, wrist, q2_range_rad, q3_range_rad)");
    }
    p.servo_arm_compliance = c;
  }
  p.servo_natural_frequency_rad_s = vector6(sv, "natural_frequency_rad_s", p.servo_natural_frequency_rad_s, file, "servo");
  p.servo_damping = vector6(sv, "damping", p.servo_damping, file, "servo");
  p.servo_delay_s = vector6(sv, "delay_s", p.servo_delay_s, file, "servo");
  try {
    p.check();
  } catch (const InvalidInputError& e) {
    throw RobotModelError(file + ": " + e.what());
  }
  return p;
}

ControllerProfile ControllerProfile::for_robot(const RobotModel& robot) {
  const std::filesystem::path f = std::filesystem::path(robot.folder()) / "controller.yaml";
  if (!robot.folder().empty() && std::filesystem::exists(f)) return load(f.string());
  const bool fanuc = robot.vendor() == "FANUC" || robot.vendor() == "Fanuc" || robot.vendor() == "fanuc";
  return defaults(fanuc ? ControllerVendor::Fanuc : ControllerVendor::Abb);
}

}  // namespace curvetrack::controller
