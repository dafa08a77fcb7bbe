#include "curvetrack/acceleration_limits.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "curvetrack/error.hpp"

namespace curvetrack {
namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

// Index i of the grid cell [g[i], g[i+1]] holding x and the weight of g[i+1]; clamped at the edges.
void locate(const std::vector<double>& g, double x, std::size_t& i, double& w) {
  if (g.size() == 1 || x <= g.front()) { i = 0; w = 0.0; return; }
  if (x >= g.back()) { i = g.size() - 2; w = 1.0; return; }
  i = static_cast<std::size_t>(std::upper_bound(g.begin(), g.end(), x) - g.begin()) - 1;
  w = (x - g[i]) / (g[i + 1] - g[i]);
}

}  // namespace

AccelerationTable AccelerationTable::read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw RobotModelError("cannot open acceleration table '" + path + "'");
  std::string line;
  if (!std::getline(in, line)) throw RobotModelError(path + ": empty acceleration table");
  const auto header = split_csv(line);
  const bool directional = header.size() == 7;
  if (header.size() != 7 && header.size() != 5)
    throw RobotModelError(path + ": header must have 7 columns (q2_rad,q3_rad,j1_acc,j2_acc_pos,"
                          "j2_acc_neg,j3_acc_pos,j3_acc_neg) or 5 (q2_rad,q3_rad,j1_acc,j2_acc,j3_acc)");
  std::map<std::pair<double, double>, std::array<double, 6>> rows;
  std::set<double> q2s, q3s;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    const auto cells = split_csv(line);
    if (cells.size() != header.size())
      throw RobotModelError(path + ": row " + std::to_string(row) + " has " + std::to_string(cells.size()) +
                            " columns, expected " + std::to_string(header.size()));
    std::vector<double> v;
    for (const auto& c : cells) {
      char* end = nullptr;
      const double x = std::strtod(c.c_str(), &end);
      if (end == c.c_str() || !std::isfinite(x))
        throw RobotModelError(path + ": row " + std::to_string(row) + ": '" + c + "' is not a finite number");
      v.push_back(x);
    }
    std::array<double, 6> a;
    if (directional) a = {v[2], v[2], v[3], v[4], v[5], v[6]};
    else a = {v[2], v[2], v[3], v[3], v[4], v[4]};
    for (double x : a)
      if (!(x > 0)) throw RobotModelError(path + ": row " + std::to_string(row) + ": accelerations must be > 0");
    rows[{v[0], v[1]}] = a;
    q2s.insert(v[0]);
    q3s.insert(v[1]);
  }
  AccelerationTable t;
  t.source = path;
  t.q2_grid_rad.assign(q2s.begin(), q2s.end());
  t.q3_grid_rad.assign(q3s.begin(), q3s.end());
  if (rows.size() != t.q2_grid_rad.size() * t.q3_grid_rad.size() || rows.empty())
    throw RobotModelError(path + ": the (q2, q3) points do not form a full rectangular grid (" +
                          std::to_string(rows.size()) + " points, " + std::to_string(t.q2_grid_rad.size()) +
                          " x " + std::to_string(t.q3_grid_rad.size()) + " grid values)");
  for (auto& col : t.values) col.resize(rows.size());
  for (std::size_t i = 0; i < t.q2_grid_rad.size(); ++i)
    for (std::size_t j = 0; j < t.q3_grid_rad.size(); ++j) {
      const auto& a = rows.at({t.q2_grid_rad[i], t.q3_grid_rad[j]});
      for (int k = 0; k < 6; ++k) t.values[k][i * t.q3_grid_rad.size() + j] = a[k];
    }
  return t;
}

double AccelerationTable::lookup(int slot, double q2, double q3) const {
  if (slot < 0 || slot > 5) throw InvalidInputError("acceleration table slot " + std::to_string(slot) + " is not in 0..5");
  return lookup_all(q2, q3)[slot];
}

std::array<double, 6> AccelerationTable::lookup_all(double q2, double q3) const {
  std::size_t i, j;
  double wi, wj;
  locate(q2_grid_rad, q2, i, wi);
  locate(q3_grid_rad, q3, j, wj);
  const std::size_t n3 = q3_grid_rad.size();
  const std::size_t i1 = std::min(i + 1, q2_grid_rad.size() - 1), j1 = std::min(j + 1, n3 - 1);
  std::array<double, 6> out;
  for (int k = 0; k < 6; ++k) {
    const std::vector<double>& v = values[k];
    out[k] = (1 - wi) * ((1 - wj) * v[i * n3 + j] + wj * v[i * n3 + j1]) +
             wi * ((1 - wj) * v[i1 * n3 + j] + wj * v[i1 * n3 + j1]);
  }
  return out;
}

AccelerationLimits::AccelerationLimits(const Vector6d& constant_rad_s2) : constant_(constant_rad_s2) {
  for (int j = 0; j < 6; ++j)
    if (!(constant_[j] > 0) || !std::isfinite(constant_[j]))
      throw InvalidInputError("acceleration limit of J" + std::to_string(j + 1) + " must be a positive number");
}

AccelerationLimits::AccelerationLimits(const Vector6d& constant_rad_s2, AccelerationTable table)
    : constant_(constant_rad_s2), table_(std::move(table)), has_table_(true) {
  for (int j = 3; j < 6; ++j)
    if (!(constant_[j] > 0) || !std::isfinite(constant_[j]))
      throw InvalidInputError("acceleration limit of J" + std::to_string(j + 1) + " must be a positive number");
}

Vector6d AccelerationLimits::at(const Vector6d& q) const {
  Vector6d a = constant_;
  if (has_table_) {
    const std::array<double, 6> t = table_.lookup_all(q[1], q[2]);
    for (int j = 0; j < 3; ++j) a[j] = std::min(t[2 * j], t[2 * j + 1]);
  }
  return a;
}

Vector6d AccelerationLimits::at(const Vector6d& q, const Vector6d& acceleration) const {
  Vector6d a = constant_;
  if (has_table_) {
    const std::array<double, 6> t = table_.lookup_all(q[1], q[2]);
    for (int j = 0; j < 3; ++j) a[j] = t[2 * j + (acceleration[j] < 0 ? 1 : 0)];
  }
  return a;
}

}  // namespace curvetrack
