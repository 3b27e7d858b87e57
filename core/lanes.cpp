#include "core/lanes.hpp"

#include "core/vehicle.hpp"

#include <cstdlib>
#include <cstring>
#include <initializer_list>

namespace pfmc::lanes {

namespace generic { extern const Kernels kKernels; }
namespace avx2 { extern const Kernels kKernels; }
namespace avx512 { extern const Kernels kKernels; }

void set_vehicle(ActuateBlock& b, int l, const VehicleLimits& lim) {
  const VehicleParams& vp = *lim.params;
  b.limits[l] = &lim;
  b.horizon_s[l] = vp.response_time_s;
  b.inv_response_time_s[l] = lim.inv_response_time_s;
  b.tan_gamma_steep[l] = lim.tan_gamma_steep;
  b.tan_gamma_shallow[l] = lim.tan_gamma_shallow;
  b.min_airspeed_mps[l] = vp.min_airspeed_mps;
  b.max_airspeed_mps[l] = vp.max_airspeed_mps;
  b.max_turn_accel_mps2[l] = lim.max_turn_accel_mps2;
  b.max_turn_rate_rad_s[l] = vp.max_turn_rate_rad_s;
  b.max_gamma_rate_rad_s[l] = vp.max_gamma_rate_rad_s;
  b.max_airspeed_rate_mps2[l] = vp.max_airspeed_rate_mps2;
}

int pair_lanes(int n_parafoils) {
  const int pairs = n_parafoils * (n_parafoils - 1) / 2;
  return (pairs + kWidth - 1) / kWidth * kWidth;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::generic: return "generic";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
  }
  return "unknown";
}

const Kernels* kernels_for(Isa isa) {
  switch (isa) {
    case Isa::generic: return &generic::kKernels;
    case Isa::avx2:
      return __builtin_cpu_supports("avx2") ? &avx2::kKernels : nullptr;
    case Isa::avx512:
      // The set the avx512 build is compiled for (core/CMakeLists.txt).
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                     __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw")
                 ? &avx512::kKernels
                 : nullptr;
  }
  return nullptr;
}

const Kernels& kernels() {
  static const Kernels& chosen = []() -> const Kernels& {
    __builtin_cpu_init();  // in case this runs before libgcc's own initialisation
    const char* want = std::getenv("PFMC_SIMD");
    for (Isa isa : {Isa::avx512, Isa::avx2, Isa::generic}) {
      if (want && std::strcmp(want, isa_name(isa)) != 0) continue;
      if (const Kernels* k = kernels_for(isa)) return *k;
    }
    // Nothing asked for, or what was asked for cannot run here: the widest that can.
    for (Isa isa : {Isa::avx512, Isa::avx2})
      if (const Kernels* k = kernels_for(isa)) return *k;
    return generic::kKernels;
  }();
  return chosen;
}

}  // namespace pfmc::lanes
