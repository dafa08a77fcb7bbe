#include "curvetrack/redundancy/placement.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include <nlopt.hpp>

#include "curvetrack/error.hpp"

namespace curvetrack::redundancy {
namespace {

Eigen::Matrix3d rotation_of(const Eigen::Vector3d& r) {
  const double a = r.norm();
  if (a < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, r / a).toRotationMatrix();
}

IkBranch branch_from_index(int i) {
  if (i < 0 || i > 7) throw InvalidInputError("placement: IK branch index " + std::to_string(i) + " is not in 0..7");
  return IkBranch{(i & 4) == 0, (i & 2) == 0, (i & 1) != 0};
}

}  // namespace

void PlacementOptions::validate() const {
  tool_roll.validate();
  if (!(limit_margin_rad >= 0) || !std::isfinite(limit_margin_rad))
    throw InvalidInputError("PlacementOptions: limit_margin_rad must be finite and >= 0");
  if (!(wrist_margin_rad >= 0) || !(wrist_margin_rad < M_PI / 2))
    throw InvalidInputError("PlacementOptions: wrist_margin_rad must be in [0, pi/2)");
  if (!std::isfinite(floor_z_mm)) throw InvalidInputError("PlacementOptions: floor_z_mm must be finite");
  if (roll_bias_knots < 0 || roll_bias_knots > 16)
    throw InvalidInputError("PlacementOptions: roll_bias_knots must be in 0..16");
  if (!(roll_bias_bound_rad_per_mm > 0) || !std::isfinite(roll_bias_bound_rad_per_mm))
    throw InvalidInputError("PlacementOptions: roll_bias_bound_rad_per_mm must be finite and > 0");
  try {
    orientation_turn.validate();
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(std::string("PlacementOptions: ") + e.what());
  }
}

void PlacementProblem::check_decision(const Decision& x, const char* what) const {
  if (x.size() != decision_size())
    throw InvalidInputError(std::string(what) + ": the decision vector has " + std::to_string(x.size()) +
                            " entries, expected " + std::to_string(decision_size()) +
                            " [rx, ry, rz, tx, ty, tz, theta" + (options_.roll_bias_knots > 0 ? ", roll bias knots" : "") + "]");
}

PlacementProblem::PlacementProblem(const RobotModel& robot, const Pose& flange_T_tcp, const Points3& positions,
                                   const Points3& normals, PlacementOptions options)
    : solver_(robot, flange_T_tcp, (options.validate(), options.tool_roll)),
      positions_(positions),
      normals_(normals),
      options_(options),
      robot_(robot),
      flange_T_tcp_(flange_T_tcp) {
  if (positions.rows() < 3) throw InvalidInputError("placement: the curve needs at least 3 points");
  if (normals.rows() != positions.rows())
    throw InvalidInputError("placement: " + std::to_string(positions.rows()) + " positions but " +
                            std::to_string(normals.rows()) + " normals");
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    if (!positions.row(i).allFinite() || !normals.row(i).allFinite())
      throw InvalidInputError("placement: curve row " + std::to_string(i) + " is not finite");
    const double nn = normals.row(i).norm();
    if (!(nn > 1e-9)) throw InvalidInputError("placement: normal row " + std::to_string(i) + " is zero");
    normals_.row(i) /= nn;
  }
  if (!solver_.ik())
    throw KinematicStructureError("placement: robot '" + robot.name() +
                                  "' has no analytic IK: " + InverseKinematics::structure_problem(robot));
  centroid_ = positions_.colwise().mean().transpose();
  s_ = arc_length(positions_);
  for (Eigen::Index i = 1; i < s_.size(); ++i)
    if (!(s_[i] > s_[i - 1]))
      throw InvalidInputError("placement: curve points " + std::to_string(i - 1) + " and " + std::to_string(i) +
                              " coincide");
}

SearchBox PlacementProblem::search_box() const {
  const OrthoParallelParameters& a = solver_.ik()->parameters();
  const double tool = flange_T_tcp_.translation().norm();
  const double reach = std::abs(a.shoulder_offset_mm) + a.upper_arm_mm + a.forearm_mm + a.wrist_to_flange_mm + tool;
  const double h = a.shoulder_height_mm;
  const Eigen::Index k = options_.roll_bias_knots;
  SearchBox b;
  b.lower.resize(decision_size());
  b.upper.resize(decision_size());
  b.lower.head<7>() << -M_PI, -M_PI, -M_PI, 0.0, -reach, std::max(options_.floor_z_mm, h - reach), -M_PI;
  b.upper.head<7>() << M_PI, M_PI, M_PI, reach, reach, h + reach, M_PI;
  b.lower.tail(k).setConstant(-options_.roll_bias_bound_rad_per_mm);
  b.upper.tail(k).setConstant(options_.roll_bias_bound_rad_per_mm);
  return b;
}

Pose PlacementProblem::part_pose(const Decision& x) const {
  check_decision(x, "placement");
  if (!x.allFinite()) throw InvalidInputError("placement: the decision vector holds NaN or inf");
  Pose T = Pose::Identity();
  T.linear() = rotation_of(x.head<3>());
  T.translation() = x.segment<3>(3) - T.linear() * centroid_;
  return T;
}

Decision PlacementProblem::decision_of(const Pose& T, double theta) const {
  const Eigen::AngleAxisd aa(T.linear());
  Decision x = Decision::Zero(decision_size());
  x.head<3>() = aa.axis() * aa.angle();
  x.segment<3>(3) = T.linear() * centroid_ + T.translation();
  x[6] = theta;
  return x;
}

void PlacementProblem::place(const Decision& x, Points3& P, Points3& N) const {
  const Pose T = part_pose(x);
  P = (positions_ * T.linear().transpose()).rowwise() + T.translation().transpose();
  N = normals_ * T.linear().transpose();
}

CandidateResult PlacementProblem::evaluate_into(const Decision& x, const IkBranch& branch, CandidateDetail* d) const {
  CandidateResult r;
  Points3 P, N;
  place(x, P, N);
  const Eigen::Index n = P.rows();
  const double zmin = P.col(2).minCoeff();
  if (d) {
    d->part_pose = part_pose(x);
    d->positions = P;
    d->normals = N;
  }
  if (zmin < options_.floor_z_mm) {
    const double depth = options_.floor_z_mm - zmin;
    r.objective = 3000.0 + std::min(1000.0, depth);
    r.message = "the placed curve goes " + std::to_string(depth) + " mm below the floor";
    return r;
  }
  const Eigen::VectorXd bias = x.tail(options_.roll_bias_knots);
  ToolRollResult tr = solver_.resolve(P, N, x[6], branch, bias.size() > 0 ? &bias : nullptr);
  r.limit_distance_rad = tr.min_limit_distance_rad;
  if (!tr.success) {
    r.failed_point = tr.failed_point;
    r.reason = tr.reason;
    r.objective = 1000.0 + 1000.0 * (1.0 - static_cast<double>(tr.failed_point) / static_cast<double>(n));
    r.message = tr.message;
    if (d) d->tool_roll = std::move(tr);
    return r;
  }
  if (options_.limit_margin_rad > 0 && tr.min_limit_distance_rad < options_.limit_margin_rad) {
    r.objective = 1.0 + 999.0 * (options_.limit_margin_rad - tr.min_limit_distance_rad) / options_.limit_margin_rad;
    r.message = "the path comes within " + std::to_string(tr.min_limit_distance_rad) + " rad of a joint limit";
    if (d) d->tool_roll = std::move(tr);
    return r;
  }
  if (options_.wrist_margin_rad > 0) {
    double wrist = M_PI / 2;
    Eigen::Vector3d p;
    Eigen::Matrix3d R;
    Jacobian6d J;
    for (Eigen::Index i = 0; i < tr.joints.rows(); ++i) {
      solver_.kinematics().fk_jacobian(tr.joints.row(i).transpose(), p, R, J);
      const Eigen::Vector3d w4 = J.block<3, 1>(3, 3), w6 = J.block<3, 1>(3, 5);
      wrist = std::min(wrist, std::atan2(w4.cross(w6).norm(), std::abs(w4.dot(w6))));
    }
    r.wrist_angle_rad = wrist;
    if (wrist < options_.wrist_margin_rad) {
      r.objective = 1.0 + 999.0 * (options_.wrist_margin_rad - wrist) / options_.wrist_margin_rad;
      r.message = "the wrist comes within " + std::to_string(wrist) + " rad of its singularity";
      if (d) d->tool_roll = std::move(tr);
      return r;
    }
  }
  SpeedLimitProfile sp = path_speed_limits(robot_, tr.joints, s_);
  if (options_.orientation_turn.active())
    cap_speed_limits(sp, orientation_turn_speed_limits(solver_.kinematics(), tr.joints, s_, options_.orientation_turn));
  r.feasible = true;
  r.min_speed_mm_s = sp.min_speed_limit_mm_s;
  r.uniform_speed_mm_s = sp.uniform_speed_mm_s;
  r.objective = -sp.min_speed_limit_mm_s;
  if (d) {
    d->tool_roll = std::move(tr);
    d->speed = std::move(sp);
  }
  return r;
}

CandidateResult PlacementProblem::evaluate(const Decision& x, const IkBranch& branch) const {
  return evaluate_into(x, branch, nullptr);
}

CandidateDetail PlacementProblem::evaluate_detail(const Decision& x, const IkBranch& branch) const {
  CandidateDetail d;
  d.result = evaluate_into(x, branch, &d);
  return d;
}

std::vector<CandidateResult> PlacementProblem::evaluate_population(const Eigen::Ref<const DecisionArray>& X,
                                                                   const std::vector<int>& branches,
                                                                   int threads) const {
  const Eigen::Index m = X.rows();
  if (X.cols() != decision_size())
    throw InvalidInputError("evaluate_population: candidates have " + std::to_string(X.cols()) + " columns, expected " +
                            std::to_string(decision_size()));
  if (static_cast<Eigen::Index>(branches.size()) != m)
    throw InvalidInputError("evaluate_population: " + std::to_string(m) + " candidates but " +
                            std::to_string(branches.size()) + " branch indices");
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!X.row(i).allFinite())
      throw InvalidInputError("evaluate_population: candidate row " + std::to_string(i) + " holds NaN or inf");
    branch_from_index(branches[i]);
  }
  if (threads < 0) throw InvalidInputError("evaluate_population: threads must be >= 0");
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<CandidateResult> out(m);
  std::atomic<Eigen::Index> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&]() {
    for (;;) {
      const Eigen::Index i = next.fetch_add(1);
      if (i >= m) return;
      try {
        out[i] = evaluate(X.row(i).transpose(), branch_from_index(branches[i]));
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = m;
        return;
      }
    }
  };
  const int nt = static_cast<int>(std::min<Eigen::Index>(threads, std::max<Eigen::Index>(m, 1)));
  if (nt <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(nt);
    for (int t = 0; t < nt; ++t) pool.emplace_back(work);
    for (auto& th : pool) th.join();
  }
  if (error) std::rethrow_exception(error);
  return out;
}

RefineResult PlacementProblem::refine(const Decision& x0, const IkBranch& branch, const SearchBox& box,
                                      int max_evaluations, const std::string& algorithm,
                                      const Decision& initial_step) const {
  check_decision(x0, "refine: x0");
  check_decision(initial_step, "refine: initial_step");
  check_decision(box.lower, "refine: box lower");
  check_decision(box.upper, "refine: box upper");
  const int dim = static_cast<int>(decision_size());
  if (!x0.allFinite()) throw InvalidInputError("refine: x0 holds NaN or inf");
  if (max_evaluations < 1) throw InvalidInputError("refine: max_evaluations must be >= 1");
  for (int i = 0; i < dim; ++i)
    if (!(box.lower[i] <= box.upper[i])) throw InvalidInputError("refine: box bound " + std::to_string(i) + " is inverted");
  if (!initial_step.allFinite() || (initial_step.array() <= 0).any())
    throw InvalidInputError("refine: initial_step must be finite and > 0");
  nlopt::algorithm alg;
  if (algorithm == "bobyqa") alg = nlopt::LN_BOBYQA;
  else if (algorithm == "cobyla") alg = nlopt::LN_COBYLA;
  else if (algorithm == "neldermead") alg = nlopt::LN_NELDERMEAD;
  else if (algorithm == "sbplx") alg = nlopt::LN_SBPLX;
  else if (algorithm == "minimax") alg = nlopt::LN_COBYLA;
  else throw InvalidInputError("refine: unknown algorithm '" + algorithm + "' (bobyqa, cobyla, neldermead, sbplx, minimax)");

  RefineResult best;
  best.x = x0.cwiseMax(box.lower).cwiseMin(box.upper);
  best.objective = evaluate(best.x, branch).objective;
  best.evaluations = 1;
  if (max_evaluations == 1) {
    best.stop_reason = "max evaluations";
    return best;
  }
  if (algorithm == "minimax") {
    refine_minimax(branch, box, max_evaluations, initial_step, best);
    return best;
  }
  struct Ctx {
    const PlacementProblem* self;
    IkBranch branch;
    RefineResult* best;
  } ctx{this, branch, &best};
  nlopt::opt opt(alg, static_cast<unsigned>(dim));
  opt.set_lower_bounds(std::vector<double>(box.lower.data(), box.lower.data() + dim));
  opt.set_upper_bounds(std::vector<double>(box.upper.data(), box.upper.data() + dim));
  opt.set_maxeval(max_evaluations - 1);
  opt.set_xtol_rel(1e-6);
  opt.set_initial_step(std::vector<double>(initial_step.data(), initial_step.data() + dim));
  opt.set_min_objective(
      [](unsigned n, const double* xv, double*, void* data) -> double {
        Ctx* c = static_cast<Ctx*>(data);
        const Decision x = Eigen::Map<const Decision>(xv, n);
        const double f = c->self->evaluate(x, c->branch).objective;
        ++c->best->evaluations;
        if (f < c->best->objective) {
          c->best->objective = f;
          c->best->x = x;
        }
        return f;
      },
      &ctx);
  std::vector<double> xs(best.x.data(), best.x.data() + dim);
  double fval = 0;
  try {
    const nlopt::result res = opt.optimize(xs, fval);
    switch (res) {
      case nlopt::MAXEVAL_REACHED: best.stop_reason = "max evaluations"; break;
      case nlopt::XTOL_REACHED: best.stop_reason = "x tolerance"; break;
      case nlopt::FTOL_REACHED: best.stop_reason = "f tolerance"; break;
      default: best.stop_reason = "nlopt result " + std::to_string(static_cast<int>(res)); break;
    }
  } catch (const Error&) {
    throw;  // our own errors (bad input) must not be mistaken for an optimiser stop
  } catch (const nlopt::roundoff_limited&) {
    best.stop_reason = "round-off limited";
  } catch (const std::runtime_error& e) {
    // NLopt signals ordinary failures (e.g. BOBYQA on a flat penalty plateau) by exceptions; the best
    // point seen so far is still valid.
    best.stop_reason = std::string("nlopt: ") + e.what();
  }
  return best;
}

void PlacementProblem::refine_minimax(const IkBranch& branch, const SearchBox& box, int max_evaluations,
                                      const Decision& initial_step, RefineResult& best) const {
  // Variables [x; t] with t in units of 100 mm/s; minimise -t subject to t - v_k(x) / 100 <= 0 for
  // every station k.  A penalised candidate puts every v_k at -objective (< 0): all constraints violated.
  const int dim = static_cast<int>(decision_size());
  const double t0 = best.objective < 0 ? -best.objective / 100.0 : 0.0;
  if (!(t0 > 0)) {
    best.stop_reason = "start point infeasible (minimax needs a feasible start)";
    return;
  }
  struct Ctx {
    const PlacementProblem* self;
    IkBranch branch;
    RefineResult* best;
    int dim;
    Decision last_x;
    Eigen::VectorXd last_v;  // v_k / 100 at last_x
  } ctx{this, branch, &best, dim, Decision(), Eigen::VectorXd()};
  const unsigned m = static_cast<unsigned>(size());
  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(dim + 1));
  std::vector<double> lo(box.lower.data(), box.lower.data() + dim), hi(box.upper.data(), box.upper.data() + dim);
  lo.push_back(0.0);
  hi.push_back(HUGE_VAL);
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_maxeval(std::max(1, max_evaluations - 1));
  opt.set_xtol_rel(1e-6);
  std::vector<double> step(initial_step.data(), initial_step.data() + dim);
  step.push_back(0.01 * t0);
  opt.set_initial_step(step);
  opt.set_min_objective([](unsigned n, const double* v, double*, void*) -> double { return -v[n - 1]; }, nullptr);
  opt.add_inequality_mconstraint(
      [](unsigned mm, double* result, unsigned n, const double* v, double*, void* data) {
        Ctx* c = static_cast<Ctx*>(data);
        const Decision x = Eigen::Map<const Decision>(v, c->dim);
        if (!(c->last_x.size() == x.size() && c->last_x == x)) {
          CandidateDetail d;
          d.result = c->self->evaluate_into(x, c->branch, &d);
          ++c->best->evaluations;
          if (d.result.objective < c->best->objective) {
            c->best->objective = d.result.objective;
            c->best->x = x;
          }
          c->last_x = x;
          c->last_v = d.result.feasible ? Eigen::VectorXd(d.speed.speed_limit_mm_s / 100.0)
                                        : Eigen::VectorXd::Constant(mm, -d.result.objective / 100.0);
        }
        for (unsigned k = 0; k < mm; ++k) result[k] = v[n - 1] - c->last_v[k];
      },
      &ctx, std::vector<double>(m, 1e-9));
  std::vector<double> xs(best.x.data(), best.x.data() + dim);
  xs.push_back(t0 * 0.999);
  double fval = 0;
  try {
    const nlopt::result res = opt.optimize(xs, fval);
    best.stop_reason = res == nlopt::MAXEVAL_REACHED ? "max evaluations"
                       : res == nlopt::XTOL_REACHED  ? "x tolerance"
                                                     : "nlopt result " + std::to_string(static_cast<int>(res));
  } catch (const Error&) {
    throw;
  } catch (const nlopt::roundoff_limited&) {
    best.stop_reason = "round-off limited";
  } catch (const std::runtime_error& e) {
    best.stop_reason = std::string("nlopt: ") + e.what();
  }
}

}  // namespace curvetrack::redundancy
