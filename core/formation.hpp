// Consensus leader-follower formation control (Eq. 18–23) and the stability
// check of Eq. 24–31. Parafoil 0 is the leader.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/scenario.hpp"

namespace pfmc {

/// Incoming edges per parafoil: in[i] lists (j, w_ij) for every g_ij = 1.
struct Graph {
  struct In { int from; double weight; };
  std::vector<std::vector<In>> in;
  static Graph build(int n_parafoils, const std::vector<Edge>& edges);
};

/// Followers (indices ≥ 1) that no directed path from the leader reaches.
/// Empty means the graph has a spanning tree rooted at the leader.
std::vector<int> unreachable_followers(int n_parafoils, const std::vector<Edge>& edges);

/// Σ_j g_ij w_ij (x_i − x_j − h_ij), the summed consensus error of parafoil i
/// [m]. Neighbours with active[j] == 0 (landed) are left out; null means all.
Vec2 consensus_error_m(const Graph& g, int i, const Vec2* x_m, const Vec2* offsets_m,
                       const char* active = nullptr);

/// Σ_j g_ij w_ij (v_i − v_j), the summed velocity disagreement [m/s].
Vec2 consensus_velocity_mps(const Graph& g, int i, const Vec2* v_mps, const char* active = nullptr);

/// Eq. 19: u_form = −k Σ_j g_ij w_ij (x_i − x_j − h_ij) [m/s²], k = k_position_s2.
Vec2 formation_term_mps2(const FormationParams& f, const Graph& g, int i, const Vec2* x_m);

/// Eq. 20: u_vel = v̇_d − λ(v_i − v_d) − η Σ_j g_ij w_ij (v_i − v_j) [m/s²],
/// with the consensus sum already formed (consensus_velocity_mps).
Vec2 velocity_term_mps2(double lambda_s, double eta_s, const Vec2& v_i_mps,
                        const Vec2& consensus_velocity_mps, const Vec2& v_d_mps,
                        const Vec2& v_d_dot_mps2);

/// Eq. 23: P_ik = 200 / exp(|x_i − x_k| / 13.5)^1.5.
double repulsion_weight(double distance_m);

/// Σ_k P_ik (x_i − x_k) over the n_rel neighbours with rel_m[k] = x_i − x_k [m].
Vec2 repulsion_sum_m(const Vec2* rel_m, int n_rel);

/// Eq. 22: u_obs = k_V·V_i + ρ0 Σ_k P_ik (x_i − x_k) [m/s²], with V_i the
/// parafoil's SVV resultant [m/s] and the sum from repulsion_sum_m (or
/// accumulated pairwise, one P per pair).
Vec2 obstacle_term_mps2(double k_v_s, double rho0, const Vec2& svv_mps, const Vec2& repulsion_sum_m);

/// What Eq. 18 needs about one follower at one step.
struct FollowerInputs {
  Vec2 consensus_error_m = Vec2::Zero();       ///< consensus_error_m(): Σ g w (x_i − x_j − h_ij)
  Vec2 consensus_velocity_mps = Vec2::Zero();  ///< consensus_velocity_mps(): Σ g w (v_i − v_j)
  Vec2 v_mps = Vec2::Zero();                   ///< the follower's ground velocity
  Vec2 v_d_mps = Vec2::Zero();                 ///< formation reference velocity
  Vec2 v_d_dot_mps2 = Vec2::Zero();
  Vec2 svv_mps = Vec2::Zero();                 ///< its own SVV resultant V_i
  Vec2 v_svv_mps = Vec2::Zero();               ///< V_i's direction at the ground speed it can fly
  Vec2 repulsion_sum_m = Vec2::Zero();         ///< Σ_k P_ik (x_i − x_k)
  double avoidance_weight = 0.0;               ///< a_i in [0, 1]
  double nearest_m = 1e30;                     ///< predicted nearest-neighbour distance
  /// Unit direction away from the terrain acting on it (its V_P's), or zero:
  /// the pull of Eq. 19 and v_d lose their components against it.
  Vec2 terrain_away = Vec2::Zero();
};

/// Eq. 18, u_i = u_form + u_vel + u_obs, with pfmc's limits and priorities
/// (docs/model.md): the Eq. 19 term is saturated at max_formation_accel_mps2;
/// the avoidance weight a hands the reference velocity to v_svv and scales
/// the formation terms and v̇_d by (1 − a); the separation factor (1 at
/// separation_full_m, 0 at separation_zero_m) scales Eq. 19 and the η
/// consensus; Eq. 22's k_V·V_i is weighted by a; with terrain_away set, the
/// Eq. 19 term and v_d lose their components toward the terrain. With a = 0,
/// no terrain, neighbours far away and no saturation this is exactly
/// Eq. 19 + 20 + 22 [m/s²].
Vec2 follower_command_mps2(const FormationParams& f, const FollowerInputs& in);

/// Eq. 30: the closed-loop matrix of the followers' linearised error dynamics
/// (per horizontal axis), state (ξ, ζ) with ξ_i = x_i − x_0 − h_i and
/// ζ_i = v_i − v_d: A = [[0, I], [−k H, −(λ I + η H)]], H = follower Laplacian
/// plus the leader's pinning weights. Size 2(n−1).
Eigen::MatrixXd closed_loop_matrix(const FormationParams& f, int n_parafoils);

}  // namespace pfmc
