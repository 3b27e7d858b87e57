#include "core/formation.hpp"

#include <algorithm>
#include <cmath>

#include "core/stages.hpp"

namespace pfmc {

Graph Graph::build(int n_parafoils, const std::vector<Edge>& edges) {
  Graph g;
  g.in.resize(n_parafoils);
  for (const Edge& e : edges) g.in[e.to].push_back({e.from, e.weight});
  return g;
}

std::vector<int> unreachable_followers(int n_parafoils, const std::vector<Edge>& edges) {
  std::vector<char> seen(n_parafoils, 0);
  std::vector<int> stack{0};
  seen[0] = 1;
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    for (const Edge& e : edges) {
      if (e.from == j && e.weight > 0.0 && !seen[e.to]) {
        seen[e.to] = 1;
        stack.push_back(e.to);
      }
    }
  }
  std::vector<int> out;
  for (int i = 1; i < n_parafoils; ++i)
    if (!seen[i]) out.push_back(i);
  return out;
}

Vec2 consensus_error_m(const Graph& g, int i, const Vec2* x_m, const Vec2* offsets_m,
                       const char* active) {
  Vec2 e = Vec2::Zero();
  for (const Graph::In& in : g.in[i]) {
    if (active && !active[in.from]) continue;
    e += in.weight * (x_m[i] - x_m[in.from] - (offsets_m[i] - offsets_m[in.from]));
  }
  return e;
}

Vec2 consensus_velocity_mps(const Graph& g, int i, const Vec2* v_mps, const char* active) {
  Vec2 c = Vec2::Zero();
  for (const Graph::In& in : g.in[i]) {
    if (active && !active[in.from]) continue;
    c += in.weight * (v_mps[i] - v_mps[in.from]);
  }
  return c;
}

Vec2 formation_term_mps2(const FormationParams& f, const Graph& g, int i, const Vec2* x_m) {
  return -f.k_position_s2 * consensus_error_m(g, i, x_m, f.offsets_m.data());
}

Vec2 velocity_term_mps2(double lambda_s, double eta_s, const Vec2& v_i_mps,
                        const Vec2& consensus_velocity_mps, const Vec2& v_d_mps,
                        const Vec2& v_d_dot_mps2) {
  return v_d_dot_mps2 - lambda_s * (v_i_mps - v_d_mps) - eta_s * consensus_velocity_mps;
}

double repulsion_weight(double distance_m) { return stages::repulsion_weight(distance_m); }

Vec2 repulsion_sum_m(const Vec2* rel_m, int n_rel) {
  Vec2 rep = Vec2::Zero();
  for (int k = 0; k < n_rel; ++k) rep += repulsion_weight(rel_m[k].norm()) * rel_m[k];
  return rep;
}

Vec2 obstacle_term_mps2(double k_v_s, double rho0, const Vec2& svv_mps, const Vec2& repulsion_sum_m) {
  return k_v_s * svv_mps + rho0 * repulsion_sum_m;
}

Vec2 follower_command_mps2(const FormationParams& f, const FollowerInputs& in) {
  const double a = in.avoidance_weight;
  // Clear of everyone (the usual case) needs no division.
  const double sep = in.nearest_m >= f.separation_full_m ? 1.0
                     : in.nearest_m <= f.separation_zero_m
                         ? 0.0
                         : (in.nearest_m - f.separation_zero_m) / (f.separation_full_m - f.separation_zero_m);
  const double keep = (1.0 - a) * sep;  // how much formation keeping is allowed now
  Vec2 u_form = -f.k_position_s2 * in.consensus_error_m;
  const double un2 = u_form.squaredNorm();
  if (un2 > f.max_formation_accel_mps2 * f.max_formation_accel_mps2) u_form *= f.max_formation_accel_mps2 / std::sqrt(un2);
  Vec2 v_d = in.v_d_mps;
  const Vec2& away = in.terrain_away;
  if (away.x() != 0.0 || away.y() != 0.0) {
    u_form -= std::min(0.0, u_form.dot(away)) * away;
    v_d -= std::min(0.0, v_d.dot(away)) * away;
  }
  const Vec2 v_ref = (1.0 - a) * v_d + a * in.v_svv_mps;
  const Vec2 u_vel = velocity_term_mps2(f.lambda_s, keep * f.eta_s, in.v_mps, in.consensus_velocity_mps, v_ref,
                                        (1.0 - a) * in.v_d_dot_mps2);
  return keep * u_form + u_vel + obstacle_term_mps2(a * f.k_v_s, f.rho0, in.svv_mps, in.repulsion_sum_m);
}

Eigen::MatrixXd closed_loop_matrix(const FormationParams& f, int n_parafoils) {
  const int m = n_parafoils - 1;
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(m, m);
  for (const Edge& e : f.edges) {
    if (e.to == 0) continue;  // the leader follows v_d, not its followers
    h(e.to - 1, e.to - 1) += e.weight;
    if (e.from != 0) h(e.to - 1, e.from - 1) -= e.weight;
  }
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * m, 2 * m);
  a.topRightCorner(m, m).setIdentity();
  a.bottomLeftCorner(m, m) = -f.k_position_s2 * h;
  a.bottomRightCorner(m, m) = -(f.lambda_s * Eigen::MatrixXd::Identity(m, m) + f.eta_s * h);
  return a;
}

}  // namespace pfmc
