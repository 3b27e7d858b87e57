#pragma once
// Constants that the scalar code (core/fastmath.hpp, core/formation.cpp) and
// the lane kernels (core/simd.hpp, core/lanes_kernels.cpp) must agree on to
// the bit. Nothing but constants: the kernel translation units, built for
// wider instruction sets, include this and must not define inline functions.
//
// Sources: the sin/cos kernels and the π/2 splitting are fdlibm's (Sun
// Microsystems, 1993, k_sin.c, k_cos.c, e_rem_pio2.c), the exp reduction and
// polynomial fdlibm's e_exp.c, the atan rational approximation Cephes' atan.c
// (S. L. Moshier, 1984–2000).

namespace pfmc::fm::constants {

namespace sin_kernel {  // sin on [−π/4, π/4]
inline constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                        S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                        S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
}  // namespace sin_kernel

namespace cos_kernel {  // cos on [−π/4, π/4]
inline constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                        C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                        C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
}  // namespace cos_kernel

namespace pio2 {  // reduction by multiples of π/2
inline constexpr double kInvPio2 = 6.36619772367581382433e-01;
// π/2 in three 33-bit parts: k·part is exact for |k| < 2^20.
inline constexpr double kPio2_1 = 1.57079632673412561417e+00, kPio2_2 = 6.07710050630396597660e-11,
                        kPio2_3 = 2.02226624871116645580e-21;
inline constexpr double kPio4 = 0.78539816339744830962;  // no reduction at or below
inline constexpr double kMaxReduced = 1.6e6;              // beyond: <cmath>
}  // namespace pio2

namespace atan_rational {
inline constexpr double P0 = -8.750608600031904122785e-01, P1 = -1.615753718733365076637e+01,
                        P2 = -7.500855792314704667340e+01, P3 = -1.228866684490136173410e+02,
                        P4 = -6.485021904942025371773e+01;
inline constexpr double Q0 = 2.485846490142306297962e+01, Q1 = 1.650270098316988542046e+02,
                        Q2 = 4.328810604912902668951e+02, Q3 = 4.853903996359136964868e+02,
                        Q4 = 1.945506571482613964425e+02;
inline constexpr double kT3P8 = 2.41421356237309504880;          // tan 3π/8
inline constexpr double kMoreBits = 6.123233995736765886130e-17;  // π/2 − fl(π/2)
inline constexpr double kPio2 = 1.57079632679489661923, kPio4 = 7.85398163397448309616e-01;
}  // namespace atan_rational

namespace atan2_quadrants {
inline constexpr double kPi = 3.14159265358979323846, kPio2 = 1.57079632679489661923;
inline constexpr double kPiLo = 1.2246467991473532e-16;  // π − fl(π)
}  // namespace atan2_quadrants

namespace exp_reduction {
inline constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
inline constexpr double kInvLn2 = 1.44269504088896338700e+00;
inline constexpr double P1 = 1.66666666666666019037e-01, P2 = -2.77777777770155933842e-03,
                        P3 = 6.61375632143793436117e-05, P4 = -1.65339022054652515390e-06,
                        P5 = 4.13813679705723846039e-08;
inline constexpr double kMaxArgument = 708.0;  // beyond: <cmath>
}  // namespace exp_reduction

}  // namespace pfmc::fm::constants

namespace pfmc {
/// Eq. 23's repulsion weight P(d) = 200 e^(−1.5 d / 13.5), its scale and exponent per metre.
inline constexpr double kRepulsionScale = 200.0;
inline constexpr double kRepulsionExponent_per_m = -1.5 / 13.5;
}  // namespace pfmc
