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
  s.tangential_speed_softening = p.servo_tangential_speed_softening;
  s.tangential_softening_exponent = p.servo_tangential_softening_exponent;
  s.tangential_softening_window_s = p.servo_tangential_softening_window_s;
  s.compliance_matrix_s2 = p.servo_compliance_matrix_s2;
  s.coupling_window_s = p.servo_coupling_window_s;
  s.curvature_smoothing_s = p.servo_curvature_smoothing_s;
  s.swing_inertia_radius_mm = p.servo_swing_inertia_radius_mm;
  s.arm_compliance = p.servo_arm_compliance;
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
  // k > 0 here, so truncation is the floor (std::floor costs a dozen instructions without SSE4.1).
  const long k0 = static_cast<long>(k);
  const double f = k - static_cast<double>(k0);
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

// The curvature part u_k = q''(s_k) v_k^2 with q''(s) averaged over a Gaussian window of sigma samples,
// weighted by v^2: v_k^2 sum_m g_m u_{k+m} / sum_m g_m v_{k+m}^2 (window cut at 3.5 sigma and at the
// ends).  Zero where the reference rests: nothing deflects before the motion starts.
void smooth_curvature_part(std::vector<Vector6d>& u, const std::vector<double>& v2, double sigma) {
  const long n = static_cast<long>(u.size());
  const long h = static_cast<long>(std::ceil(3.5 * sigma));
  if (h < 1 || n == 0) return;
  std::vector<double> g(2 * h + 1);
  for (long m = -h; m <= h; ++m) g[m + h] = std::exp(-0.5 * static_cast<double>(m * m) / (sigma * sigma));
  std::vector<Vector6d> out(n, Vector6d::Zero());
  for (long k = 0; k < n; ++k) {
    if (!(v2[k] > 0)) continue;
    Vector6d num = Vector6d::Zero();
    double den = 0.0;
    for (long m = std::max(-h, -k); m <= std::min(h, n - 1 - k); ++m) {
      num += g[m + h] * u[k + m];
      den += g[m + h] * v2[k + m];
    }
    if (den > 0) out[k] = num * (v2[k] / den);
  }
  u.swap(out);
}

}  // namespace

std::vector<Vector6d> track_reference(const std::vector<Vector6d>& r_in, const std::vector<double>& s_in, double dt,
                                      const ServoResponse& sv, double tol, long& offset,
                                      const std::vector<double>& swing_r2) {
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
  // Filtered signals over [0, n - 1 + extra]; extra covers the read-ahead and the settling.  LowPass
  // filters the reference itself.  Deflection filters the reference's joint acceleration a (centred
  // second differences on the sample grid), each joint's through its own filter, and the deflection is
  // the compliance times the filtered acceleration.  With a tangential compliance a is split into the
  // path-acceleration part q' s'' (q' = dq/ds, s'' from the arc length samples), deflecting with C_t
  // (divided by 1 + softening (s' / 1000 mm/s)^exponent, s' the reference speed of the sample or the
  // highest within +- the softening window), and the rest (the joint path's curvature at speed),
  // deflecting with C.  With a coupled matrix the
  // curvature part is split once more: its slow component over +- coupling_window (the steady load of
  // plateaus and arcs) deflects with the matrix, the rest (corner pulses) with the per-joint C; a zero
  // window gives all of it to the matrix.
  const bool split = deflection && sv.tangential_compliance_s2.has_value();
  const bool coupled = deflection && sv.compliance_matrix_s2.has_value();
  const long half_window = coupled ? std::lround(sv.coupling_window_s / dt) : 0;
  const bool smoothed = split && sv.curvature_smoothing_s > 0;  // the profile check asks for the split
  if ((split || half_window > 0 || smoothed) && s_in.size() != r_in.size())
    throw InvalidInputError("servo: a tangential compliance, a coupling window or a curvature smoothing needs one arc length sample per reference sample");
  const bool swing = deflection && sv.swing_inertia_radius_mm > 0;
  if (swing && swing_r2.size() != r_in.size())
    throw InvalidInputError("servo: the inertia-rate term needs one wrist-centre distance per reference sample");
  const double inv_R2 = swing ? 1.0 / (sv.swing_inertia_radius_mm * sv.swing_inertia_radius_mm) : 0.0;
  const Vector6d& Cd = sv.compliance_s2;
  const Vector6d Ct = split ? *sv.tangential_compliance_s2 : Vector6d::Zero();
  const double softening = split ? sv.tangential_speed_softening : 0.0;
  const double softening_exponent = sv.tangential_softening_exponent;
  const long softening_window = softening > 0 ? std::lround(sv.tangential_softening_window_s / dt) : 0;
  const Matrix6d Cm = coupled ? *sv.compliance_matrix_s2 : Matrix6d::Zero();
  // The arm compliance deflects with the whole acceleration, through a bank of its own.
  const ArmCompliance* arm = deflection && sv.arm_compliance ? &*sv.arm_compliance : nullptr;
  std::vector<Vector6d> curv, tang, slow, total;  // Deflection inputs (rad/s^2)
  if (deflection) {
    curv.assign(n, Vector6d::Zero());
    if (split) tang.assign(n, Vector6d::Zero());
    if (arm) total.assign(n, Vector6d::Zero());
    auto s_at = [&](long k) { return k < pad ? 0.0 : s_in[k - pad]; };
    // The softening's speed (m/s) per sample: the reference TCP speed, or its highest value within the
    // window (a running maximum over a short window: a plain scan is cheap enough).
    std::vector<double> soft_speed;
    if (softening > 0) {
      std::vector<double> v(n, 0.0);
      for (long k = 1; k + 1 < n; ++k) v[k] = (s_at(k + 1) - s_at(k - 1)) / (2.0 * dt) * 1e-3;
      soft_speed = v;
      if (softening_window > 0)
        for (long k = 1; k + 1 < n; ++k)
          for (long m = std::max(1L, k - softening_window); m <= std::min(n - 2, k + softening_window); ++m)
            soft_speed[k] = std::max(soft_speed[k], v[m]);
    }
    for (long k = 1; k + 1 < n; ++k) {
      const Vector6d a = (r[k + 1] - 2.0 * r[k] + r[k - 1]) / (dt * dt);
      if (arm) total[k] = a;
      if (!split) {
        curv[k] = a;
        continue;
      }
      const double ds = s_at(k + 1) - s_at(k - 1);
      const double sdd = (s_at(k + 1) - 2.0 * s_at(k) + s_at(k - 1)) / (dt * dt);
      // At rest (no arc length to differentiate over) all of the acceleration speeds the path up.
      tang[k] = ds > 1e-9 ? Vector6d((r[k + 1] - r[k - 1]) / ds * sdd) : a;
      curv[k] = a - tang[k];
      // The softening scales the filter's input: the same as scaling C_t sample by sample, before the
      // filter spreads it.
      if (softening > 0) {
        const double v_m_s = soft_speed[k];
        tang[k] /= 1.0 + softening * (softening_exponent == 2.0 ? v_m_s * v_m_s : std::pow(v_m_s, softening_exponent));
      }
    }
    if (swing) {
      // J1's torque d/dt(I1 q1') = I1 q1'' + I1' q1', I1 ~ r^2 + const: the second part as an acceleration
      // (centred differences; zero at rest).  It is a velocity product, so it joins the curvature part.
      auto r2_at = [&](long k) { return k < pad ? swing_r2.front() : swing_r2[k - pad]; };
      for (long k = 1; k + 1 < n; ++k) {
        const double r2_dot = (r2_at(k + 1) - r2_at(k - 1)) / (2.0 * dt);
        const double q1_dot = (r[k + 1][0] - r[k - 1][0]) / (2.0 * dt);
        curv[k][0] += r2_dot * q1_dot * inv_R2;
      }
    }
    // The reference speed squared per sample, (mm/s)^2, for the s'^2-weighted averages below.
    std::vector<double> v2;
    if (smoothed || (coupled && half_window > 0)) {
      v2.assign(n, 0.0);
      for (long k = 1; k + 1 < n; ++k) v2[k] = std::pow((s_at(k + 1) - s_at(k - 1)) / (2.0 * dt), 2);
    }
    if (smoothed) smooth_curvature_part(curv, v2, sv.curvature_smoothing_s / dt);
    if (coupled && half_window == 0) {
      slow.swap(curv);
    } else if (coupled) {
      // The slow part is the current s'^2 times the s'^2-weighted moving average of q''(s): on plateaus
      // and arcs the moving average of the curvature part, zero at rest (no deflection before the
      // motion starts or after it stops).  Running sums, zeros beyond the ends.
      slow.assign(n, Vector6d::Zero());
      Vector6d sum = Vector6d::Zero();
      double sum_v2 = 0.0;
      for (long k = -half_window; k < n; ++k) {
        if (k + half_window < n) {
          sum += curv[k + half_window];
          sum_v2 += v2[k + half_window];
        }
        if (k >= 0) {
          if (sum_v2 > 1e-12 * (1.0 + v2[k])) slow[k] = sum * (v2[k] / sum_v2);
          if (k - half_window >= 0) {
            sum -= curv[k - half_window];
            sum_v2 -= v2[k - half_window];
          }
        }
      }
      for (long k = 0; k < n; ++k) curv[k] -= slow[k];
    }
  }
  std::vector<SecondOrderStep> steps;
  steps.reserve(6);
  for (int j = 0; j < 6; ++j) {
    // Joints usually share one filter: integrate its step matrices once.
    if (j > 0 && w[j] == w[j - 1] && zeta[j] == zeta[j - 1])
      steps.push_back(steps.back());
    else
      steps.emplace_back(w[j], zeta[j], dt);
  }
  // One bank of six filters (state x, x') per signal: the per-joint curvature part (or the reference),
  // the path-acceleration part, the coupled slow part.
  struct Bank {
    const std::vector<Vector6d>* u;
    Vector6d u_end, x, v;
    std::vector<Vector6d> y;
  };
  std::vector<Bank> banks;
  const Vector6d zero = Vector6d::Zero();
  Bank* b_curv = nullptr;
  Bank* b_tang = nullptr;
  Bank* b_slow = nullptr;
  Bank* b_arm = nullptr;
  banks.reserve(4);
  if (!deflection) {
    banks.push_back({&r, r_end, r.front(), zero, {}});
  } else {
    if (!curv.empty()) b_curv = &banks.emplace_back(Bank{&curv, zero, curv.front(), zero, {}});
    if (split) b_tang = &banks.emplace_back(Bank{&tang, zero, tang.front(), zero, {}});
    if (coupled) b_slow = &banks.emplace_back(Bank{&slow, zero, slow.front(), zero, {}});
    if (arm) b_arm = &banks.emplace_back(Bank{&total, zero, total.front(), zero, {}});
  }
  const long max_extra = static_cast<long>(std::ceil(5.0 / dt));
  for (Bank& b : banks) {
    b.y.reserve(n + 64);
    b.y.push_back(b.x);
  }
  long settled_at = -1;
  const long back_cover = static_cast<long>(std::ceil(std::max(0.0, -lead.minCoeff()))) + 1;
  // Settled: LowPass output within tol of the end; Deflection: deflection below tol / 10.
  const Vector6d settle = Vector6d::Constant(deflection ? 0.1 * tol : tol);
  for (long k = 1; k < n + max_extra; ++k) {
    for (Bank& b : banks) {
      const Vector6d& u0 = k - 1 < n ? (*b.u)[k - 1] : b.u_end;
      const Vector6d& u1 = k < n ? (*b.u)[k] : b.u_end;
      for (int j = 0; j < 6; ++j) {
        if (w[j] <= 0) {
          b.x[j] = u1[j];
          continue;
        }
        const SecondOrderStep& st = steps[j];
        const double xj = st.phi[0][0] * b.x[j] + st.phi[0][1] * b.v[j] + st.g0[0] * u0[j] + st.g1[0] * u1[j];
        const double vj = st.phi[1][0] * b.x[j] + st.phi[1][1] * b.v[j] + st.g0[1] * u0[j] + st.g1[1] * u1[j];
        b.x[j] = xj;
        b.v[j] = vj;
      }
      b.y.push_back(b.x);
    }
    if (k >= n - 1) {
      Vector6d off = deflection ? Vector6d::Zero() : Vector6d(banks[0].x - r_end);
      if (b_curv) off += Cd.cwiseProduct(b_curv->x);
      if (b_tang) off += Ct.cwiseProduct(b_tang->x);
      if (b_slow) off += Cm * b_slow->x;
      if (b_arm) off += arm->deflection(b_arm->x, r_end[1], r_end[2]);
      const bool done = (off.cwiseAbs().array() <= settle.array()).all();
      if (done && settled_at < 0) settled_at = k;
      if (!done) settled_at = -1;
      // Stop once settled and the most delayed joint's output window is covered.
      if (settled_at >= 0 && k >= n - 1 + back_cover) break;
    }
  }
  const long ny = static_cast<long>(banks[0].y.size());
  // Every joint's filter reads ahead by the same group delay (one filter for all, as fitted): the
  // coupled deflection is the matrix times the filtered slow part, sample by sample.
  const bool uniform_group = (group.array() == group[0]).all();
  std::vector<Vector6d> slow_deflection;
  if (b_slow && uniform_group) {
    slow_deflection.reserve(b_slow->y.size());
    for (const Vector6d& y : b_slow->y) slow_deflection.push_back(Cm * y);
  }
  // Output until it has settled on the end.
  std::vector<Vector6d> out;
  out.reserve(ny);
  Vector6d arm_y = Vector6d::Zero();
  for (long i = 0;; ++i) {
    Vector6d o;
    for (int j = 0; j < 6; ++j) {
      if (deflection) {
        const double tr = static_cast<double>(i) - delay[j];
        const double rj = tr <= 0 ? r.front()[j] : (tr >= n - 1 ? r_end[j] : sample_at(r, tr, j));
        // Each source joint's filtered acceleration read ahead by its own filter's group delay.
        double d = 0.0;
        if (b_curv) d += Cd[j] * sample_at(b_curv->y, tr + group[j], j);
        if (b_tang) d += Ct[j] * sample_at(b_tang->y, tr + group[j], j);
        if (b_slow && uniform_group) {
          d += sample_at(slow_deflection, tr + group[j], j);
        } else if (b_slow) {
          for (int k = 0; k < 6; ++k)
            if (Cm(j, k) != 0.0) d += Cm(j, k) * sample_at(b_slow->y, tr + group[k], k);
        }
        if (b_arm) arm_y[j] = sample_at(b_arm->y, tr + group[j], j);
        o[j] = rj + d;
      } else {
        o[j] = sample_at(banks[0].y, static_cast<double>(i) + lead[j], j);
      }
    }
    if (b_arm) {
      // Each joint's filtered acceleration as read above, the coefficients at the reference joints
      // of J2/J3's output time (the arm joints share one delay in the fitted profiles; J2's is used).
      const double tr = static_cast<double>(i) - delay[1];
      const double q2 = tr <= 0 ? r.front()[1] : (tr >= n - 1 ? r_end[1] : sample_at(r, tr, 1));
      const double q3 = tr <= 0 ? r.front()[2] : (tr >= n - 1 ? r_end[2] : sample_at(r, tr, 2));
      o += arm->deflection(arm_y, q2, q3);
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

std::vector<Vector6d> retime_along_path(const std::vector<Vector6d>& q, std::vector<double> sigma,
                                        const std::vector<double>& target) {
  const long n = static_cast<long>(q.size());
  if (static_cast<long>(sigma.size()) != n || static_cast<long>(target.size()) != n)
    throw InvalidInputError("retime_along_path: " + std::to_string(n) + " samples but " + std::to_string(sigma.size()) +
                            " along-path coordinates and " + std::to_string(target.size()) + " targets");
  for (long i = 0; i < n; ++i)
    if (!std::isfinite(sigma[i]) || !std::isfinite(target[i]))
      throw InvalidInputError("retime_along_path: sample " + std::to_string(i) + " has a non-finite along-path coordinate or target");
  if (n == 0) return {};
  for (long i = 1; i < n; ++i) sigma[i] = std::max(sigma[i], sigma[i - 1]);
  std::vector<Vector6d> out(n);
  double at = 0.0;  // fractional sample index of the previous output (never decreases)
  long j = 0;       // sigma[j] < target <= sigma[j + 1] for the current target, when inside
  for (long i = 0; i < n; ++i) {
    const double tg = target[i];
    double k;
    if (tg <= sigma.front()) {
      k = 0.0;
    } else if (tg >= sigma.back()) {
      k = static_cast<double>(n - 1);
    } else {
      // Targets mostly advance by a sample or so: walk from the previous bracket.
      while (j > 0 && sigma[j] >= tg) --j;
      while (j + 1 < n - 1 && sigma[j + 1] < tg) ++j;
      const double span = sigma[j + 1] - sigma[j];
      k = j + (span > 0 ? std::clamp((tg - sigma[j]) / span, 0.0, 1.0) : 1.0);
    }
    at = std::max(at, k);
    const long a = std::min(static_cast<long>(at), n - 1), b = std::min(a + 1, n - 1);
    const double f = at - a;
    out[i] = f > 0 ? Vector6d((1.0 - f) * q[a] + f * q[b]) : q[a];
  }
  out.back() = q.back();
  return out;
}

}  // namespace curvetrack::controller
