// Consensus formation control (Eq. 19–23) and the closed-loop stability
// matrix of Eq. 24–31 (docs/model.md §6). Every expected number is worked by hand in
// the comment next to it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "core/formation.hpp"
#include "montecarlo/config.hpp"

namespace {

using pfmc::Edge;
using pfmc::FormationParams;
using pfmc::Vec2;

Edge edge(int to, int from, double w) {
  Edge e;
  e.to = to;
  e.from = from;
  e.weight = w;
  return e;
}

// Three parafoils: 1 hears the leader (w 1) and 2 (w 0.5); 2 hears 1 (w 2).
FormationParams three_parafoils() {
  FormationParams f;
  f.edges = {edge(1, 0, 1.0), edge(2, 1, 2.0), edge(1, 2, 0.5)};
  f.offsets_m = {Vec2(0.0, 0.0), Vec2(-30.0, 10.0), Vec2(-60.0, 20.0)};
  f.k_position_s2 = 0.1;
  return f;
}

std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& a) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(a, /*computeEigenvectors=*/false);
  EXPECT_EQ(es.info(), Eigen::Success);
  std::vector<std::complex<double>> ev(es.eigenvalues().data(), es.eigenvalues().data() + a.rows());
  std::sort(ev.begin(), ev.end(), [](auto p, auto q) { return p.real() < q.real(); });
  return ev;
}

}  // namespace

// -------------------------------------------------------------------- Eq. 19

TEST(Formation, FormationTermThreeParafoils_Eq19) {
  const FormationParams f = three_parafoils();
  const pfmc::Graph g = pfmc::Graph::build(3, f.edges);
  const Vec2 x[3] = {Vec2(100.0, 200.0), Vec2(80.0, 215.0), Vec2(20.0, 250.0)};
  // Parafoil 1: from 0 (w 1): x1 − x0 − (h1 − h0) = (−20, 15) − (−30, 10) = (10, 5);
  //             from 2 (w 0.5): x1 − x2 − (h1 − h2) = (60, −35) − (30, −10) = (30, −25) → (15, −12.5).
  //             Σ = (25, −7.5); u = −0.1·Σ = (−2.5, 0.75).
  const Vec2 e1 = pfmc::consensus_error_m(g, 1, x, f.offsets_m.data());
  EXPECT_NEAR(e1.x(), 25.0, 1e-12);
  EXPECT_NEAR(e1.y(), -7.5, 1e-12);
  const Vec2 u1 = pfmc::formation_term_mps2(f, g, 1, x);
  EXPECT_NEAR(u1.x(), -2.5, 1e-12);
  EXPECT_NEAR(u1.y(), 0.75, 1e-12);
  // Parafoil 2: from 1 (w 2): x2 − x1 − (h2 − h1) = (−60, 35) − (−30, 10) = (−30, 25) → (−60, 50);
  //             u = −0.1·(−60, 50) = (6, −5).
  const Vec2 u2 = pfmc::formation_term_mps2(f, g, 2, x);
  EXPECT_NEAR(u2.x(), 6.0, 1e-12);
  EXPECT_NEAR(u2.y(), -5.0, 1e-12);
  // The leader receives from nobody: u = 0.
  const Vec2 u0 = pfmc::formation_term_mps2(f, g, 0, x);
  EXPECT_EQ(u0.x(), 0.0);
  EXPECT_EQ(u0.y(), 0.0);
  // A perfect formation (x_i = x_0 + h_i) has zero error everywhere.
  const Vec2 xf[3] = {Vec2(5.0, 7.0), Vec2(-25.0, 17.0), Vec2(-55.0, 27.0)};
  EXPECT_NEAR(pfmc::formation_term_mps2(f, g, 1, xf).norm(), 0.0, 1e-12);
  EXPECT_NEAR(pfmc::formation_term_mps2(f, g, 2, xf).norm(), 0.0, 1e-12);
}

TEST(Formation, ConsensusErrorSkipsInactiveNeighbours_Eq19) {
  const FormationParams f = three_parafoils();
  const pfmc::Graph g = pfmc::Graph::build(3, f.edges);
  const Vec2 x[3] = {Vec2(100.0, 200.0), Vec2(80.0, 215.0), Vec2(20.0, 250.0)};
  const char active[3] = {1, 1, 0};  // parafoil 2 has landed
  // Only the leader's edge remains for parafoil 1: (10, 5).
  const Vec2 e1 = pfmc::consensus_error_m(g, 1, x, f.offsets_m.data(), active);
  EXPECT_NEAR(e1.x(), 10.0, 1e-12);
  EXPECT_NEAR(e1.y(), 5.0, 1e-12);
}

// -------------------------------------------------------------------- Eq. 20

TEST(Formation, VelocityTermHandExample_Eq20) {
  const FormationParams f = three_parafoils();
  const pfmc::Graph g = pfmc::Graph::build(3, f.edges);
  const Vec2 v[3] = {Vec2(9.0, -3.0), Vec2(10.0, -2.0), Vec2(8.0, -1.0)};
  // Σ_j g_1j w_1j (v_1 − v_j) = 1·(1, 1) + 0.5·(2, −1) = (2, 0.5).
  const Vec2 c1 = pfmc::consensus_velocity_mps(g, 1, v);
  EXPECT_NEAR(c1.x(), 2.0, 1e-12);
  EXPECT_NEAR(c1.y(), 0.5, 1e-12);
  // λ = 0.5, η = 0.3, v_d = (9, −3), v̇_d = (0.2, −0.1):
  // u = (0.2, −0.1) − 0.5·((10, −2) − (9, −3)) − 0.3·(2, 0.5)
  //   = (0.2 − 0.5 − 0.6, −0.1 − 0.5 − 0.15) = (−0.9, −0.75).
  const Vec2 u = pfmc::velocity_term_mps2(0.5, 0.3, v[1], c1, Vec2(9.0, -3.0), Vec2(0.2, -0.1));
  EXPECT_NEAR(u.x(), -0.9, 1e-12);
  EXPECT_NEAR(u.y(), -0.75, 1e-12);
  // On the reference with no disagreement only v̇_d remains.
  const Vec2 u0 = pfmc::velocity_term_mps2(0.5, 0.3, Vec2(9.0, -3.0), Vec2::Zero(), Vec2(9.0, -3.0),
                                           Vec2(0.2, -0.1));
  EXPECT_NEAR(u0.x(), 0.2, 1e-12);
  EXPECT_NEAR(u0.y(), -0.1, 1e-12);
}

// -------------------------------------------------------------------- Eq. 23

TEST(Formation, RepulsionWeight_Eq23) {
  // 0 m: 200/exp(0)^1.5 = 200.
  EXPECT_NEAR(pfmc::repulsion_weight(0.0), 200.0, 1e-12);
  // 13.5 m: 200/exp(1)^1.5 = 200/e^1.5 = 200/4.4816890703380645 = 44.626032029685964.
  EXPECT_NEAR(pfmc::repulsion_weight(13.5), 44.626032029685964, 1e-9);
  // 50 m: 200/exp(50/13.5)^1.5 = 200·e^(−5.555555…) = 200·0.0038659201398728 = 0.7731840278945615.
  EXPECT_NEAR(pfmc::repulsion_weight(50.0), 0.7731840278945615, 1e-12);
}

// -------------------------------------------------------------------- Eq. 22

TEST(Formation, ObstacleTermHandExample_Eq22) {
  // k_V = 1.5, ρ0 = 0.02, V_i = (3, −4); neighbours at x_i − x_k = (13.5, 0), (0, −20), (30, 40).
  // P(13.5) = 44.626032029685964, P(20) = 200 e^(−2.2222…) = 21.67360464437917, P(50) = 0.7731840278945615.
  // Σ P·rel = (602.45143240, 0) + (0, −433.47209289) + (23.19552084, 30.92736112)
  //         = (625.64695324, −402.54473177); ×ρ0 → (12.51293906, −8.05089464).
  // k_V V = (4.5, −6). u = (17.012939064751947, −14.05089463543602).
  const Vec2 rel[3] = {Vec2(13.5, 0.0), Vec2(0.0, -20.0), Vec2(30.0, 40.0)};
  const Vec2 u = pfmc::obstacle_term_mps2(1.5, 0.02, Vec2(3.0, -4.0), pfmc::repulsion_sum_m(rel, 3));
  EXPECT_NEAR(u.x(), 17.012939064751947, 1e-9);
  EXPECT_NEAR(u.y(), -14.05089463543602, 1e-9);
  // No neighbours: only k_V V.
  const Vec2 u0 = pfmc::obstacle_term_mps2(1.5, 0.02, Vec2(3.0, -4.0), pfmc::repulsion_sum_m(rel, 0));
  EXPECT_NEAR(u0.x(), 4.5, 1e-12);
  EXPECT_NEAR(u0.y(), -6.0, 1e-12);
}

// ------------------------------------------------------------ graph reachability

TEST(Formation, UnreachableFollowersEmptyForSpanningTree_Eq29) {
  // 0 → 1 → 2 → 3 (chain), plus 2 → 1 back: every follower reachable from the leader.
  const std::vector<Edge> e = {edge(1, 0, 1.0), edge(2, 1, 1.0), edge(1, 2, 1.0), edge(3, 2, 1.0)};
  EXPECT_TRUE(pfmc::unreachable_followers(4, e).empty());
}

TEST(Formation, UnreachableFollowersListed_Eq29) {
  // 1 hears 0; 2 and 3 only hear each other: no path 0 → 2 or 0 → 3.
  const std::vector<Edge> e = {edge(1, 0, 1.0), edge(2, 3, 1.0), edge(3, 2, 1.0)};
  const std::vector<int> lost = pfmc::unreachable_followers(4, e);
  ASSERT_EQ(lost.size(), 2u);
  EXPECT_EQ(lost[0], 2);
  EXPECT_EQ(lost[1], 3);
  // Edge direction matters: 1 → 0 (the leader hears 1) does not make 1 reachable.
  const std::vector<int> lost2 = pfmc::unreachable_followers(2, {edge(0, 1, 1.0)});
  ASSERT_EQ(lost2.size(), 1u);
  EXPECT_EQ(lost2[0], 1);
}

// ---------------------------------------------------------- Eq. 24–31, closed loop

TEST(Formation, ClosedLoopMatrixMatchesHandBuilt_Eq24_Eq30) {
  FormationParams f;
  // Followers 1, 2, 3: 1 hears 0 (w 1) and 2 (w 0.5); 2 hears 1 (w 0.5); 3 hears 2 (w 2).
  f.edges = {edge(1, 0, 1.0), edge(1, 2, 0.5), edge(2, 1, 0.5), edge(3, 2, 2.0)};
  f.k_position_s2 = 0.05;
  f.lambda_s = 0.5;
  f.eta_s = 0.3;
  // H = L_followers + pinning:
  //   row 1: 1 (pin) + 0.5 on the diagonal, −0.5 toward 2 → [1.5, −0.5, 0]
  //   row 2: [−0.5, 0.5, 0]
  //   row 3: [0, −2, 2]
  Eigen::Matrix3d h;
  h << 1.5, -0.5, 0.0, -0.5, 0.5, 0.0, 0.0, -2.0, 2.0;
  // A = [[0, I], [−k H, −(λ I + η H)]]: e.g. A(3,0) = −0.05·1.5 = −0.075, A(3,3) = −(0.5 + 0.45) = −0.95,
  // A(5,1) = −0.05·(−2) = 0.1, A(5,4) = −0.3·(−2) = 0.6, A(5,5) = −(0.5 + 0.6) = −1.1.
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(6, 6);
  expected.topRightCorner(3, 3) = Eigen::Matrix3d::Identity();
  expected.bottomLeftCorner(3, 3) = -0.05 * h;
  expected.bottomRightCorner(3, 3) = -(0.5 * Eigen::Matrix3d::Identity() + 0.3 * h);
  const Eigen::MatrixXd a = pfmc::closed_loop_matrix(f, 4);
  ASSERT_EQ(a.rows(), 6);
  ASSERT_EQ(a.cols(), 6);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(a(r, c), expected(r, c), 1e-15) << "A(" << r << "," << c << ")";
  EXPECT_NEAR(a(3, 0), -0.075, 1e-15);
  EXPECT_NEAR(a(3, 3), -0.95, 1e-15);
  EXPECT_NEAR(a(5, 1), 0.1, 1e-15);
  EXPECT_NEAR(a(5, 4), 0.6, 1e-15);
  EXPECT_NEAR(a(5, 5), -1.1, 1e-15);
}

TEST(Formation, ClosedLoopStableForReachableGraph_Eq29_Eq31) {
  FormationParams f;
  f.edges = {edge(1, 0, 1.0), edge(1, 2, 0.5), edge(2, 1, 0.5), edge(3, 2, 2.0)};
  f.k_position_s2 = 0.05;
  f.lambda_s = 0.5;
  f.eta_s = 0.3;
  // Each eigenvalue μ of H gives s² + (λ + ημ)s + kμ = 0. H's eigenvalues: 2 (row 3 is decoupled
  // from below) and those of [[1.5, −0.5], [−0.5, 0.5]]: 1 ± 1/√2 = 1.7071067811865475, 0.2928932188134525.
  //   μ = 2:       s² + 1.1 s + 0.1 = (s + 0.1)(s + 1) → −0.1, −1.
  //   μ = 1.70711: s² + 1.0121320 s + 0.0853553 → −0.09285000262499032, −0.9192820317309738.
  //   μ = 0.29289: s² + 0.5878680 s + 0.0146447 → −0.02606736430275991, −0.5618006013412759.
  const auto ev = eigenvalues(pfmc::closed_loop_matrix(f, 4));
  const double expected[6] = {-1.0, -0.9192820317309738, -0.5618006013412759,
                              -0.1, -0.09285000262499032, -0.02606736430275991};
  ASSERT_EQ(ev.size(), 6u);
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(ev[k].real(), expected[k], 1e-9);
    EXPECT_NEAR(ev[k].imag(), 0.0, 1e-9);
    EXPECT_LT(ev[k].real(), 0.0);
  }
}

TEST(Formation, ClosedLoopHasZeroEigenvalueWithUnreachableFollower_Eq29_Eq31) {
  FormationParams f;
  // 1 hears 0; 2 and 3 only hear each other → their block of H is [[1, −1], [−1, 1]], singular.
  f.edges = {edge(1, 0, 1.0), edge(2, 3, 1.0), edge(3, 2, 1.0)};
  f.k_position_s2 = 0.05;
  f.lambda_s = 0.5;
  f.eta_s = 0.3;
  ASSERT_FALSE(pfmc::unreachable_followers(4, f.edges).empty());
  // μ = 0 gives s² + λ s = 0 → s = 0 (and −λ = −0.5): a formation error that never decays.
  const auto ev = eigenvalues(pfmc::closed_loop_matrix(f, 4));
  double smallest_abs = 1e300;
  for (const auto& z : ev) smallest_abs = std::min(smallest_abs, std::abs(z));
  EXPECT_LT(smallest_abs, 1e-9);
  // A follower that hears nobody at all: row of H is zero → again an eigenvalue 0.
  f.edges = {edge(1, 0, 1.0), edge(2, 1, 1.0)};  // follower 3 isolated
  const auto ev2 = eigenvalues(pfmc::closed_loop_matrix(f, 4));
  smallest_abs = 1e300;
  for (const auto& z : ev2) smallest_abs = std::min(smallest_abs, std::abs(z));
  EXPECT_LT(smallest_abs, 1e-9);
}

TEST(Formation, PaperConfigGraphIsStable_Eq29_Eq31) {
  const pfmc::Scenario sc = pfmc::load_scenario(std::string(PFMC_SOURCE_DIR) + "/configs/paper.json");
  const int n = sc.n_parafoils;
  const int m = n - 1;
  EXPECT_TRUE(pfmc::unreachable_followers(n, sc.formation.edges).empty());
  const Eigen::MatrixXd a = pfmc::closed_loop_matrix(sc.formation, n);
  ASSERT_EQ(a.rows(), 2 * m);
  const auto ev = eigenvalues(a);
  double largest_real = -1e300;
  for (const auto& z : ev) largest_real = std::max(largest_real, z.real());
  EXPECT_LT(largest_real, 0.0);
  // Independent check of the spectrum: build H from the edges here, and for each eigenvalue μ of H the
  // two roots of s² + (λ + ημ)s + kμ = 0 must be eigenvalues of A (A is block-similar to
  // diag([[0, 1], [−kμ, −(λ + ημ)]]) when H is diagonalisable).
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(m, m);
  for (const Edge& e : sc.formation.edges) {
    if (e.to == 0) continue;
    h(e.to - 1, e.to - 1) += e.weight;
    if (e.from != 0) h(e.to - 1, e.from - 1) -= e.weight;
  }
  const auto mu = eigenvalues(h);
  const double k = sc.formation.k_position_s2, lam = sc.formation.lambda_s, eta = sc.formation.eta_s;
  for (const auto& u : mu) {
    const std::complex<double> b = lam + eta * u;
    const std::complex<double> sq = std::sqrt(b * b - 4.0 * k * u);
    for (const std::complex<double> root : {(-b + sq) / 2.0, (-b - sq) / 2.0}) {
      double best = 1e300;
      for (const auto& z : ev) best = std::min(best, std::abs(z - root));
      EXPECT_LT(best, 1e-8) << "root " << root;
    }
  }
  // With paper.json as of this writing (k = 0.05, λ = 0.5, η = 0.3; follower edges two-way with weight 1,
  // followers 1, 3, 4 hearing the leader): H = [[3,−1,−1,0,0], [−1,2,−1,0,0], [−1,−1,5,−1,−1],
  // [0,0,−1,3,−1], [0,0,−1,−1,2]], eigenvalues (Jacobi, by a separate script) 0.52264765, 1.38196601,
  // 3.55192943, 3.61803399, 5.92542292. Slowest mode μ = 0.5226476519910299:
  //   s² + 0.65679430 s + 0.02613238 = 0 → s = (−0.65679430 + sqrt(0.43137875 − 0.10452953))/2
  //   = −0.04254350678154267.
  // Running the test gave a largest real part of −0.042543506782, as computed (time constant ≈ 23.5 s).
  // Not asserted as a number, so that tuning the gains does not break this test; the sign is asserted.
  std::printf("paper.json closed loop: largest eigenvalue real part %.12f\n", largest_real);
}

// -------------------------------------------------------------------- Eq. 18

namespace {
pfmc::FollowerInputs sample_follower() {
  pfmc::FollowerInputs in;
  in.consensus_error_m = Vec2(30.0, -40.0);  // |e| = 50 m
  in.consensus_velocity_mps = Vec2(1.0, 2.0);
  in.v_mps = Vec2(10.0, 1.0);
  in.v_d_mps = Vec2(11.0, 0.0);
  in.v_d_dot_mps2 = Vec2(0.0, 0.5);
  in.svv_mps = Vec2(0.0, 8.0);
  in.v_svv_mps = Vec2(0.0, 11.0);
  in.repulsion_sum_m = Vec2(5.0, 0.0);
  return in;
}
}  // namespace

TEST(Formation, CommandIsEq19PlusEq20PlusEq22WhenNothingLimits_Eq18) {
  pfmc::FormationParams f;
  f.k_position_s2 = 0.01;
  f.max_formation_accel_mps2 = 10.0;  // |u_form| = 0.5: not saturated
  f.lambda_s = 0.5;
  f.eta_s = 0.3;
  f.k_v_s = 0.5;
  f.rho0 = 0.02;
  const pfmc::FollowerInputs in = sample_follower();  // a = 0, neighbours far
  // u_form = −0.01·(30, −40) = (−0.3, 0.4)
  // u_vel  = (0, 0.5) − 0.5·((10, 1) − (11, 0)) − 0.3·(1, 2) = (0, 0.5) + (0.5, −0.5) − (0.3, 0.6) = (0.2, −0.6)
  // u_obs  = 0·V + 0.02·(5, 0) = (0.1, 0)     (k_V·V_i is weighted by a = 0)
  const Vec2 u = pfmc::follower_command_mps2(f, in);
  EXPECT_NEAR(u.x(), -0.3 + 0.2 + 0.1, 1e-12);
  EXPECT_NEAR(u.y(), 0.4 - 0.6, 1e-12);
}

TEST(Formation, SummedConsensusTermIsSaturated_Eq18_Eq19) {
  pfmc::FormationParams f;
  f.k_position_s2 = 0.1;               // |u_form| = 5 unsaturated
  f.max_formation_accel_mps2 = 1.0;    // → capped to 1 along −e: (−0.6, 0.8)
  f.lambda_s = 0.5;
  f.eta_s = 0.0;
  f.k_v_s = 0.0;
  f.rho0 = 0.0;
  pfmc::FollowerInputs in = sample_follower();
  in.v_mps = in.v_d_mps;
  in.v_d_dot_mps2 = Vec2::Zero();
  const Vec2 u = pfmc::follower_command_mps2(f, in);
  EXPECT_NEAR(u.x(), -0.6, 1e-12);
  EXPECT_NEAR(u.y(), 0.8, 1e-12);
}

TEST(Formation, FullAvoidancePriorityHandsTheReferenceToOwnSvv_Eq18) {
  pfmc::FormationParams f;
  f.lambda_s = 0.5;
  f.k_v_s = 0.5;
  f.rho0 = 0.02;
  pfmc::FollowerInputs in = sample_follower();
  in.avoidance_weight = 1.0;
  // No formation terms, no v̇_d: u = −λ(v − v_svv) + k_V V_i + ρ0 Σ
  //   = −0.5·((10, 1) − (0, 11)) + 0.5·(0, 8) + (0.1, 0) = (−5, 5) + (0, 4) + (0.1, 0) = (−4.9, 9)
  const Vec2 u = pfmc::follower_command_mps2(f, in);
  EXPECT_NEAR(u.x(), -4.9, 1e-12);
  EXPECT_NEAR(u.y(), 9.0, 1e-12);
}

TEST(Formation, AFollowerYieldsToTerrainItsSlotLiesBeyond_Eq18) {
  // Terrain acts with V_P pointing −x (the obstacle lies toward +x): the parts
  // of Eq. 19's pull and of v_d toward +x are dropped, the rest is kept.
  pfmc::FormationParams f;
  f.k_position_s2 = 0.01;
  f.max_formation_accel_mps2 = 10.0;
  f.lambda_s = 0.5;
  f.eta_s = 0.3;
  f.k_v_s = 0.5;
  f.rho0 = 0.02;
  pfmc::FollowerInputs in = sample_follower();  // consensus error (30, −40), v_d (11, 0)
  in.consensus_error_m = Vec2(-30.0, -40.0);    // u_form = (0.3, 0.4): pulls toward the terrain
  in.avoidance_weight = 0.5;
  const Vec2 open = pfmc::follower_command_mps2(f, in);
  in.terrain_away = Vec2(-1.0, 0.0);
  const Vec2 u = pfmc::follower_command_mps2(f, in);
  // keep = (1 − a) = 0.5. Without yielding: u_form·keep = (0.15, 0.2) and
  // λ(v_ref − v) with v_ref = ½·(11, 0) + ½·(0, 11) = (5.5, 5.5). Yielding:
  // u_form loses x → (0, 0.4)·keep = (0, 0.2); v_d loses x → v_ref = (0, 5.5),
  // so the x command falls by 0.15 (Eq. 19) + 0.5·5.5 (v_d) and y is unchanged.
  EXPECT_NEAR(open.x() - u.x(), 0.15 + 0.5 * 5.5, 1e-12);
  EXPECT_NEAR(open.y() - u.y(), 0.0, 1e-12);
  // A pull away from the terrain is not touched.
  in.consensus_error_m = Vec2(30.0, -40.0);
  in.v_d_mps = Vec2(-11.0, 0.0);
  const Vec2 away = pfmc::follower_command_mps2(f, in);
  in.terrain_away = Vec2::Zero();
  EXPECT_EQ(away, pfmc::follower_command_mps2(f, in));
}

TEST(Formation, CloseNeighbourSwitchesFormationKeepingOff_Eq18) {
  pfmc::FormationParams f;  // separation_zero 15 m, full 40 m
  f.k_position_s2 = 0.01;
  f.max_formation_accel_mps2 = 10.0;
  f.lambda_s = 0.5;
  f.eta_s = 0.3;
  f.rho0 = 0.02;
  pfmc::FollowerInputs in = sample_follower();
  in.nearest_m = 10.0;  // below separation_zero_m: Eq. 19 and the η term vanish
  // u = v̇_d − λ(v − v_d) + ρ0 Σ = (0, 0.5) + (0.5, −0.5) + (0.1, 0) = (0.6, 0)
  Vec2 u = pfmc::follower_command_mps2(f, in);
  EXPECT_NEAR(u.x(), 0.6, 1e-12);
  EXPECT_NEAR(u.y(), 0.0, 1e-12);
  in.nearest_m = 27.5;  // half way: both terms at half strength
  // ½·(−0.3, 0.4) + (0, 0.5) + (0.5, −0.5) − ½·0.3·(1, 2) + (0.1, 0) = (0.3, −0.1)
  u = pfmc::follower_command_mps2(f, in);
  EXPECT_NEAR(u.x(), 0.3, 1e-12);
  EXPECT_NEAR(u.y(), -0.1, 1e-12);
}
