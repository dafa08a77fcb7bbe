#include "curvetrack/motion_data.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <sstream>

#include "curvetrack/error.hpp"

namespace curvetrack {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out;
}

/// Shortest decimal text that reads back as the same double (for RAPID aggregates in messages/names).
std::string num(double x) {
  std::ostringstream os;
  os.precision(15);
  os << x;
  if (std::stod(os.str()) != x) {
    os.str("");
    os.precision(17);
    os << x;
  }
  return os.str();
}

// Predefined zonedata, in the order of the RAPID table (Technical reference manual "RAPID Instructions,
// Functions and Data types", 3HAC16581-1, data type zonedata, "Predefined data").  Columns: pzone_tcp,
// pzone_ori, pzone_eax (mm), zone_ori (deg), zone_leax (mm), zone_reax (deg).  The same values are the
// predefined zonedata of rpiRobotics/abb_motion_program_exec (which quotes that manual) and agree with
// the rows listed in the ABB_Primitive_Study recordings' README (z1, z10, z20, z50, z100, z200).
struct ZoneRow {
  const char* name;
  double v[6];
};
constexpr std::array<ZoneRow, 14> kAbbZones{{
    {"z0", {0.3, 0.3, 0.3, 0.03, 0.3, 0.03}},
    {"z1", {1, 1, 1, 0.1, 1, 0.1}},
    {"z5", {5, 8, 8, 0.8, 8, 0.8}},
    {"z10", {10, 15, 15, 1.5, 15, 1.5}},
    {"z15", {15, 23, 23, 2.3, 23, 2.3}},
    {"z20", {20, 30, 30, 3.0, 30, 3.0}},
    {"z30", {30, 45, 45, 4.5, 45, 4.5}},
    {"z40", {40, 60, 60, 6.0, 60, 6.0}},
    {"z50", {50, 75, 75, 7.5, 75, 7.5}},
    {"z60", {60, 90, 90, 9.0, 90, 9.0}},
    {"z80", {80, 120, 120, 12, 120, 12}},
    {"z100", {100, 150, 150, 15, 150, 15}},
    {"z150", {150, 225, 225, 23, 225, 23}},
    {"z200", {200, 300, 300, 30, 300, 30}},
}};

// Predefined speeddata v5 ... v7000 (same manual, data type speeddata): v_tcp as named, v_ori 500 deg/s,
// v_leax 5000 mm/s, v_reax 1000 deg/s for all of them.
constexpr std::array<double, 25> kAbbSpeedsMmS{5,   10,  20,  30,   40,   50,   60,   80,   100,  150,  200,  300, 400,
                                               500, 600, 800, 1000, 1500, 2000, 2500, 3000, 4000, 5000, 6000, 7000};
constexpr double kAbbVOriDegS = 500.0, kAbbVLeaxMmS = 5000.0, kAbbVReaxDegS = 1000.0;

void check_finite_nonneg(double x, const std::string& where, const char* field) {
  if (!std::isfinite(x)) throw InvalidInputError(where + "." + field + " is NaN or inf");
  if (x < 0) throw InvalidInputError(where + "." + field + " = " + num(x) + " is negative");
}

void check_positive(double x, const std::string& where, const char* field, const char* unit) {
  if (!std::isfinite(x)) throw InvalidInputError(where + "." + field + " is NaN or inf");
  if (x <= 0) throw InvalidInputError(where + "." + field + " = " + num(x) + " " + unit + " must be > 0");
}

}  // namespace

std::string to_string(Vendor v) { return v == Vendor::Abb ? "ABB" : "FANUC"; }

Vendor vendor_from_string(const std::string& text) {
  const std::string u = upper(trim(text));
  if (u == "ABB") return Vendor::Abb;
  if (u == "FANUC") return Vendor::Fanuc;
  throw InvalidInputError("unknown vendor '" + text + "' (known: ABB, FANUC)");
}

std::string to_string(ZoneKind k) {
  switch (k) {
    case ZoneKind::Fine: return "fine";
    case ZoneKind::Predefined: return "predefined";
    case ZoneKind::Custom: return "custom";
    case ZoneKind::Cnt: return "cnt";
  }
  return "?";
}

ZoneKind zone_kind_from_string(const std::string& text) {
  const std::string l = lower(trim(text));
  if (l == "fine") return ZoneKind::Fine;
  if (l == "predefined") return ZoneKind::Predefined;
  if (l == "custom") return ZoneKind::Custom;
  if (l == "cnt") return ZoneKind::Cnt;
  throw InvalidInputError("unknown zone kind '" + text + "' (known: fine, predefined, custom, cnt)");
}

std::string to_string(SpeedKind k) {
  switch (k) {
    case SpeedKind::Predefined: return "predefined";
    case SpeedKind::Max: return "max";
    case SpeedKind::Custom: return "custom";
  }
  return "?";
}

SpeedKind speed_kind_from_string(const std::string& text) {
  const std::string l = lower(trim(text));
  if (l == "predefined") return SpeedKind::Predefined;
  if (l == "max") return SpeedKind::Max;
  if (l == "custom") return SpeedKind::Custom;
  throw InvalidInputError("unknown speed kind '" + text + "' (known: predefined, max, custom)");
}

// ---- Zone ------------------------------------------------------------------------------------

std::string Zone::to_string() const {
  if (!name.empty()) return name;
  if (vendor == Vendor::Fanuc) return is_fine() ? "FINE" : "CNT" + std::to_string(cnt);
  if (is_fine()) return "fine";
  return "[FALSE," + num(pzone_tcp_mm) + "," + num(pzone_ori_mm) + "," + num(pzone_eax_mm) + "," + num(zone_ori_deg) +
         "," + num(zone_leax_mm) + "," + num(zone_reax_deg) + "]";
}

void Zone::check(const std::string& where) const {
  check_finite_nonneg(pzone_tcp_mm, where, "pzone_tcp_mm");
  check_finite_nonneg(pzone_ori_mm, where, "pzone_ori_mm");
  check_finite_nonneg(pzone_eax_mm, where, "pzone_eax_mm");
  check_finite_nonneg(zone_ori_deg, where, "zone_ori_deg");
  check_finite_nonneg(zone_leax_mm, where, "zone_leax_mm");
  check_finite_nonneg(zone_reax_deg, where, "zone_reax_deg");
  if (vendor == Vendor::Fanuc) {
    if (kind != ZoneKind::Fine && kind != ZoneKind::Cnt)
      throw InvalidInputError(where + ": a FANUC zone is FINE or CNTn, not kind '" + curvetrack::to_string(kind) + "'");
    if (cnt < 0 || cnt > 100)
      throw InvalidInputError(where + ": CNT" + std::to_string(cnt) + " is out of range (CNT0 ... CNT100)");
  } else {
    if (kind == ZoneKind::Cnt) throw InvalidInputError(where + ": an ABB zone cannot be a CNT termination");
    if (kind == ZoneKind::Predefined) {
      Zone ref;
      try {
        ref = abb_zone(name);
      } catch (const InvalidInputError& e) {
        throw InvalidInputError(where + ": " + e.what());
      }
      if (ref.kind != ZoneKind::Predefined || !(ref == *this))
        throw InvalidInputError(where + ": predefined zone '" + name + "' does not hold the RAPID table values " +
                                ref.to_string() + "; use a custom zone for other values");
    }
  }
}

bool Zone::operator==(const Zone& o) const {
  return vendor == o.vendor && kind == o.kind && name == o.name && pzone_tcp_mm == o.pzone_tcp_mm &&
         pzone_ori_mm == o.pzone_ori_mm && pzone_eax_mm == o.pzone_eax_mm && zone_ori_deg == o.zone_ori_deg &&
         zone_leax_mm == o.zone_leax_mm && zone_reax_deg == o.zone_reax_deg && cnt == o.cnt;
}

Zone abb_zone(const std::string& name) {
  const std::string l = lower(trim(name));
  Zone z;
  z.vendor = Vendor::Abb;
  if (l == "fine") {
    z.kind = ZoneKind::Fine;
    z.name = "fine";
    return z;
  }
  for (const auto& row : kAbbZones) {
    if (l == row.name) {
      z.kind = ZoneKind::Predefined;
      z.name = row.name;
      z.pzone_tcp_mm = row.v[0];
      z.pzone_ori_mm = row.v[1];
      z.pzone_eax_mm = row.v[2];
      z.zone_ori_deg = row.v[3];
      z.zone_leax_mm = row.v[4];
      z.zone_reax_deg = row.v[5];
      return z;
    }
  }
  throw InvalidInputError("unknown ABB zone '" + name + "' (known: " + join(abb_zone_names()) +
                          "; other values: a custom zonedata)");
}

Zone abb_custom_zone(double pzone_tcp_mm, double pzone_ori_mm, double pzone_eax_mm, double zone_ori_deg,
                     double zone_leax_mm, double zone_reax_deg, const std::string& name) {
  Zone z;
  z.vendor = Vendor::Abb;
  z.kind = ZoneKind::Custom;
  z.name = name;
  z.pzone_tcp_mm = pzone_tcp_mm;
  z.pzone_ori_mm = pzone_ori_mm;
  z.pzone_eax_mm = pzone_eax_mm;
  z.zone_ori_deg = zone_ori_deg;
  z.zone_leax_mm = zone_leax_mm;
  z.zone_reax_deg = zone_reax_deg;
  z.check(name.empty() ? "custom zonedata" : "custom zonedata '" + name + "'");
  return z;
}

std::vector<std::string> abb_zone_names() {
  std::vector<std::string> out{"fine"};
  for (const auto& row : kAbbZones) out.emplace_back(row.name);
  return out;
}

Zone fanuc_cnt(int cnt) {
  if (cnt < 0 || cnt > 100)
    throw InvalidInputError("FANUC CNT" + std::to_string(cnt) + " is out of range (CNT0 ... CNT100)");
  Zone z;
  z.vendor = Vendor::Fanuc;
  z.kind = ZoneKind::Cnt;
  z.cnt = cnt;
  z.name = "CNT" + std::to_string(cnt);
  return z;
}

Zone fanuc_fine() {
  Zone z;
  z.vendor = Vendor::Fanuc;
  z.kind = ZoneKind::Fine;
  z.name = "FINE";
  return z;
}

Zone fanuc_zone(const std::string& name) {
  const std::string u = upper(trim(name));
  if (u == "FINE") return fanuc_fine();
  if (u.rfind("CNT", 0) == 0) {
    const std::string digits = trim(u.substr(3));
    const bool all_digits = !digits.empty() && digits.size() <= 3 &&
                            std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); });
    if (all_digits) {
      const int n = std::stoi(digits);
      if (n <= 100) return fanuc_cnt(n);
    }
  }
  throw InvalidInputError("unknown FANUC zone '" + name + "' (known: FINE, CNT0 ... CNT100)");
}

std::vector<std::string> fanuc_zone_names() {
  std::vector<std::string> out{"FINE"};
  for (int i = 0; i <= 100; ++i) out.push_back("CNT" + std::to_string(i));
  return out;
}

// ---- Speed -----------------------------------------------------------------------------------

std::string Speed::to_string() const {
  if (!name.empty()) return name;
  if (vendor == Vendor::Fanuc) return num(v_tcp_mm_s) + "mm/sec";
  return "[" + num(v_tcp_mm_s) + "," + num(v_ori_deg_s.value_or(kAbbVOriDegS)) + "," +
         num(v_leax_mm_s.value_or(kAbbVLeaxMmS)) + "," + num(v_reax_deg_s.value_or(kAbbVReaxDegS)) + "]";
}

void Speed::check(const std::string& where) const {
  check_positive(v_tcp_mm_s, where, "v_tcp_mm_s", "mm/s");
  if (v_ori_deg_s) check_positive(*v_ori_deg_s, where, "v_ori_deg_s", "deg/s");
  if (v_leax_mm_s) check_positive(*v_leax_mm_s, where, "v_leax_mm_s", "mm/s");
  if (v_reax_deg_s) check_positive(*v_reax_deg_s, where, "v_reax_deg_s", "deg/s");
  if (vendor == Vendor::Fanuc) {
    if (kind != SpeedKind::Custom)
      throw InvalidInputError(where + ": a FANUC speed is a mm/sec value (kind custom), not '" +
                              curvetrack::to_string(kind) + "'");
    if (v_tcp_mm_s > kFanucMaxSpeedMmS)
      throw InvalidInputError(where + ": FANUC speed " + num(v_tcp_mm_s) + " mm/sec exceeds the maximum " +
                              num(kFanucMaxSpeedMmS) + " mm/sec");
  } else if (kind != SpeedKind::Custom) {
    Speed ref;
    try {
      ref = abb_speed(name);
    } catch (const InvalidInputError& e) {
      throw InvalidInputError(where + ": " + e.what());
    }
    if (!(ref == *this))
      throw InvalidInputError(where + ": predefined speed '" + name + "' does not hold the RAPID table values " +
                              ref.to_string() + "; use a custom speed for other values");
  }
}

bool Speed::operator==(const Speed& o) const {
  return vendor == o.vendor && kind == o.kind && name == o.name && v_tcp_mm_s == o.v_tcp_mm_s &&
         v_ori_deg_s == o.v_ori_deg_s && v_leax_mm_s == o.v_leax_mm_s && v_reax_deg_s == o.v_reax_deg_s;
}

Speed abb_speed(const std::string& name) {
  const std::string l = lower(trim(name));
  Speed s;
  s.vendor = Vendor::Abb;
  s.v_ori_deg_s = kAbbVOriDegS;
  s.v_leax_mm_s = kAbbVLeaxMmS;
  s.v_reax_deg_s = kAbbVReaxDegS;
  if (l == "vmax") {
    s.kind = SpeedKind::Max;
    s.name = "vmax";
    s.v_tcp_mm_s = kAbbVmaxTcpMmS;
    return s;
  }
  // "v<digits>": compared by number, so that checking a program's speeds builds no strings.
  const bool v_digits = l.size() > 1 && l.size() < 8 && l[0] == 'v' &&
                        std::all_of(l.begin() + 1, l.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  if (v_digits && l[1] != '0') {
    const double n = std::stod(l.substr(1));
    for (double v : kAbbSpeedsMmS)
      if (v == n) {
        s.kind = SpeedKind::Predefined;
        s.name = l;
        s.v_tcp_mm_s = v;
        return s;
      }
  }
  throw InvalidInputError("unknown ABB speed '" + name + "' (known: " + join(abb_speed_names()) +
                          "; other values: a custom speeddata)");
}

Speed abb_custom_speed(double v_tcp_mm_s, double v_ori_deg_s, double v_leax_mm_s, double v_reax_deg_s,
                       const std::string& name) {
  Speed s;
  s.vendor = Vendor::Abb;
  s.kind = SpeedKind::Custom;
  s.name = name;
  s.v_tcp_mm_s = v_tcp_mm_s;
  s.v_ori_deg_s = v_ori_deg_s;
  s.v_leax_mm_s = v_leax_mm_s;
  s.v_reax_deg_s = v_reax_deg_s;
  s.check(name.empty() ? "custom speeddata" : "custom speeddata '" + name + "'");
  return s;
}

std::vector<std::string> abb_speed_names() {
  std::vector<std::string> out;
  for (double v : kAbbSpeedsMmS) out.push_back("v" + std::to_string(static_cast<int>(v)));
  out.emplace_back("vmax");
  return out;
}

Speed fanuc_speed(double mm_s) {
  Speed s;
  s.vendor = Vendor::Fanuc;
  s.kind = SpeedKind::Custom;
  s.v_tcp_mm_s = mm_s;
  s.check("FANUC speed");
  s.name = num(mm_s) + "mm/sec";
  return s;
}

Speed fanuc_speed(const std::string& text) {
  std::string t = lower(trim(text));
  const std::string unit = "mm/sec";
  if (t.size() >= unit.size() && t.compare(t.size() - unit.size(), unit.size(), unit) == 0)
    t = trim(t.substr(0, t.size() - unit.size()));
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size())
    throw InvalidInputError("malformed FANUC speed '" + text + "' (expected e.g. '500mm/sec')");
  return fanuc_speed(v);
}

Zone zone_by_name(const std::string& name) {
  const std::string t = trim(name);
  if (t == "FINE" || upper(t).rfind("CNT", 0) == 0) return fanuc_zone(t);
  try {
    return abb_zone(t);
  } catch (const InvalidInputError&) {
    throw InvalidInputError("unknown zone '" + name + "' (ABB: " + join(abb_zone_names()) +
                            "; FANUC: FINE, CNT0 ... CNT100)");
  }
}

Speed speed_by_name(const std::string& name) {
  const std::string l = lower(trim(name));
  if (l.find("mm/sec") != std::string::npos) return fanuc_speed(name);
  try {
    return abb_speed(name);
  } catch (const InvalidInputError&) {
    throw InvalidInputError("unknown speed '" + name + "' (ABB: " + join(abb_speed_names()) +
                            "; FANUC: '<v>mm/sec' with 0 < v <= " + num(kFanucMaxSpeedMmS) + ")");
  }
}

}  // namespace curvetrack
