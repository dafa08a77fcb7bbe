#include "curvetrack/controller/servo.hpp"

#include <algorithm>
#include <cmath>

#include "curvetrack/error.hpp"

namespace curvetrack::controller {

ServoResponse ServoResponse::of(const ControllerProfile& p) {
  ServoResponse s;
  s.model = p.servo_model;
  s.compliance_s2 = p.servo_compliance_s2;
  s.tangential_compliance_s2 = p.servo_tangential_compliance_s2;
  s.natural_frequency_rad_s = p.servo_natural_frequency_rad_s;
  s.damping = p.servo_damping;
  s.delay_s = p.servo_delay_s;
  return s;
}

namespace {

// Linear interpolation of a sampled signal at a fractional index (held outside the samples).
inline double sample_at(const std::vector<Vector6d>& y, double k, int j) {
  const long n = static_cast<long>(y.size());
  if (k <= 0) return y.front()[j];
  if (k >= n - 1) return y.back()[j];
  const double fl = std::floor(k);
  const long k0 = static_cast<long>(fl);
  const double f = k - fl;
  return (1.0 - f) * y[k0][j] + f * y[k0 + 1][j];
}

// Exact one-sample step of x'' = w^2 (u - x) - 2 zeta w x' for an input linear over the sample:
// [x, v](k+1) = Phi [x, v](k) + G0 u(k) + G1 u(k+1).  The matrices are the responses to unit states and
// inputs, integrated once with fine RK4 steps (the system is linear: superposition is exact).
struct SecondOrderStep {
  double phi[2][2] = {{1, 0}, {0, 1}}, g0[2] = {0, 0}, g1[2] = {0, 0};

  SecondOrderStep(double w, double zeta, double dt) {
    if (!(w > 0)) return;
    const double w2 = w * w, c = 2.0 * zeta * w;
    auto response = [&](double x, double v, double u0, double u1, double out[2]) {
      constexpr int kSteps = 64;
      const double h = dt / kSteps;
      auto f = [&](double t, double xx, double vv, double& dx, double& dv) {
        const double u = u0 + (u1 - u0) * (t / dt);
        dx = vv;
        dv = w2 * (u - xx) - c * vv;
      };
      for (int k = 0; k < kSteps; ++k) {
        const double t = k * h;
        double k1x, k1v, k2x, k2v, k3x, k3v, k4x, k4v;
        f(t, x, v, k1x, k1v);
        f(t + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v, k2x, k2v);
        f(t + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v, k3x, k3v);
        f(t + h, x + h * k3x, v + h * k3v, k4x, k4v);
        x += h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
        v += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
      }
      out[0] = x;
      out[1] = v;
    };
    double r[2];
    response(1, 0, 0, 0, r);
    phi[0][0] = r[0];
    phi[1][0] = r[1];
    response(0, 1, 0, 0, r);
    phi[0][1] = r[0];
    phi[1][1] = r[1];
    response(0, 0, 1, 0, r);
    g0[0] = r[0];
    g0[1] = r[1];
    response(0, 0, 0, 1, r);
    g1[0] = r[0];
    g1[1] = r[1];
  }
};

}  // namespace

std::vector<Vector6d> track_reference(const std::vector<Vector6d>& r_in, const std::vector<double>& s_in, double dt,
                                      const ServoResponse& sv, double tol, long& offset) {
  offset = 0;
  if (r_in.empty()) return {};
  const bool deflection = sv.model == ServoModel::Deflection;
  const Vector6d& w = sv.natural_frequency_rad_s;
  const Vector6d& zeta = sv.damping;
  // Per joint (in samples): group delay of the filter, net delay, and the read-ahead of the filtered
  // signal relative to the output time.
  Vector6d group = Vector6d::Zero(), delay = Vector6d::Zero(), lead = Vector6d::Zero();
  for (int j = 0; j < 6; ++j) {
    group[j] = w[j] > 0 ? 2.0 * zeta[j] / w[j] / dt : 0.0;
    delay[j] = sv.delay_s[j] / dt;
    lead[j] = group[j] - delay[j];
  }
  // A read-ahead output starts moving before the reference does: pad the front with the start state.
  const long pad = static_cast<long>(std::ceil(std::max(0.0, lead.maxCoeff()))) + 2;
  std::vector<Vector6d> r(pad, r_in.front());
  r.insert(r.end(), r_in.begin(), r_in.end());
  const long n = static_cast<long>(r.size());
  const Vector6d& r_end = r.back();
  // Filtered signal over [0, n - 1 + extra]; extra covers the read-ahead and the settling.  LowPass
  // filters the reference itself; Deflection filters the quasi-static deflection C a, a = the
  // reference's joint acceleration (centred second differences on the sample grid; the filter is
  // linear, so this is C times the filtered acceleration), and with a tangential compliance
  // C a + (C_t - C) q' s'' (q' = dq/ds and s'' from the arc length samples).
  const bool split = deflection && sv.tangential_compliance_s2.has_value();
  if (split && s_in.size() != r_in.size())
    throw InvalidInputError("servo: a tangential compliance needs one arc length sample per reference sample");
  std::vector<Vector6d> in;
  if (deflection) {
    in.assign(n, Vector6d::Zero());
    const Vector6d dc = split ? Vector6d(*sv.tangential_compliance_s2 - sv.compliance_s2) : Vector6d::Zero();
    auto s_at = [&](long k) { return k < pad ? 0.0 : s_in[k - pad]; };
    for (long k = 1; k + 1 < n; ++k) {
      const Vector6d a = (r[k + 1] - 2.0 * r[k] + r[k - 1]) / (dt * dt);
      in[k] = sv.compliance_s2.cwiseProduct(a);
      if (!split) continue;
      const double ds = s_at(k + 1) - s_at(k - 1);
      const double sdd = (s_at(k + 1) - 2.0 * s_at(k) + s_at(k - 1)) / (dt * dt);
      // At rest (no arc length to differentiate over) all of the acceleration speeds the path up.
      const Vector6d tangential = ds > 1e-9 ? Vector6d((r[k + 1] - r[k - 1]) / ds * sdd) : a;
      in[k] += dc.cwiseProduct(tangential);
    }
  }
  const std::vector<Vector6d>& u = deflection ? in : r;
  std::vector<SecondOrderStep> steps;
  steps.reserve(6);
  for (int j = 0; j < 6; ++j) steps.emplace_back(w[j], zeta[j], dt);
  const Vector6d u_end = deflection ? Vector6d::Zero() : r_end;
  const long max_extra = static_cast<long>(std::ceil(5.0 / dt));
  std::vector<Vector6d> y;
  y.reserve(n + 64);
  Vector6d x = u.front(), v = Vector6d::Zero();
  y.push_back(x);
  long settled_at = -1;
  const long back_cover = static_cast<long>(std::ceil(std::max(0.0, -lead.minCoeff()))) + 1;
  // Settled: LowPass output within tol of the end; Deflection: deflection below tol / 10.
  const Vector6d settle = Vector6d::Constant(deflection ? 0.1 * tol : tol);
  for (long k = 1; k < n + max_extra; ++k) {
    const Vector6d& u0 = k - 1 < n ? u[k - 1] : u_end;
    const Vector6d& u1 = k < n ? u[k] : u_end;
    for (int j = 0; j < 6; ++j) {
      if (w[j] <= 0) {
        x[j] = u1[j];
        continue;
      }
      const SecondOrderStep& st = steps[j];
      const double xj = st.phi[0][0] * x[j] + st.phi[0][1] * v[j] + st.g0[0] * u0[j] + st.g1[0] * u1[j];
      const double vj = st.phi[1][0] * x[j] + st.phi[1][1] * v[j] + st.g0[1] * u0[j] + st.g1[1] * u1[j];
      x[j] = xj;
      v[j] = vj;
    }
    y.push_back(x);
    if (k >= n - 1) {
      const bool done = ((x - u_end).cwiseAbs().array() <= settle.array()).all();
      if (done && settled_at < 0) settled_at = k;
      if (!done) settled_at = -1;
      // Stop once settled and the most delayed joint's output window is covered.
      if (settled_at >= 0 && k >= n - 1 + back_cover) break;
    }
  }
  const long ny = static_cast<long>(y.size());
  // Output until it has settled on the end.
  std::vector<Vector6d> out;
  out.reserve(ny);
  for (long i = 0;; ++i) {
    Vector6d o;
    for (int j = 0; j < 6; ++j) {
      if (deflection) {
        const double tr = static_cast<double>(i) - delay[j];
        const double rj = tr <= 0 ? r.front()[j] : (tr >= n - 1 ? r_end[j] : sample_at(r, tr, j));
        o[j] = rj + sample_at(y, tr + group[j], j);
      } else {
        o[j] = sample_at(y, static_cast<double>(i) + lead[j], j);
      }
    }
    out.push_back(o);
    if (i + 1 >= n && ((o - r_end).cwiseAbs().maxCoeff() <= tol || i + 1 >= ny)) break;
  }
  // The last sample is within settle_tol of the end: snap it onto the end (a step <= settle_tol) so that
  // the trajectory ends exactly on the final reference.
  if (!out.empty() && (out.back() - r_end).cwiseAbs().maxCoeff() <= tol) out.back() = r_end;
  // Drop the padding up to the last sample at rest: sample 0 is the start state.
  long first = 0;
  while (first + 1 < static_cast<long>(out.size()) && (out[first + 1] - r_in.front()).cwiseAbs().maxCoeff() <= 1e-12) ++first;
  offset = pad - first;
  out.erase(out.begin(), out.begin() + first);
  return out;
}

}  // namespace curvetrack::controller
