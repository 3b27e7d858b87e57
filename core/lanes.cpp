#include "core/lanes.hpp"

#include <cstring>
#include <initializer_list>

namespace pfmc::lanes {

namespace generic { extern const Kernels kKernels; }
namespace avx2 { extern const Kernels kKernels; }
namespace avx512 { extern const Kernels kKernels; }

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::generic: return "generic";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
  }
  return "unknown";
}

bool parse_isa(const char* name, Isa& out) {
  for (Isa isa : {Isa::generic, Isa::avx2, Isa::avx512}) {
    if (name && std::strcmp(name, isa_name(isa)) == 0) {
      out = isa;
      return true;
    }
  }
  return false;
}

const Kernels* kernels_for(Isa isa) {
  __builtin_cpu_init();  // in case this runs before libgcc's own initialisation
  switch (isa) {
    case Isa::generic: return &generic::kKernels;
    case Isa::avx2: return __builtin_cpu_supports("avx2") ? &avx2::kKernels : nullptr;
    case Isa::avx512:
      // The set the avx512 build is compiled for (core/CMakeLists.txt).
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                     __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw")
                 ? &avx512::kKernels
                 : nullptr;
  }
  return nullptr;
}

Isa widest_isa() {
  static const Isa widest = [] {
    for (Isa isa : {Isa::avx512, Isa::avx2})
      if (kernels_for(isa)) return isa;
    return Isa::generic;
  }();
  return widest;
}

const Kernels& kernels(Isa isa) {
  const Kernels* k = kernels_for(isa);
  return k ? *k : *kernels_for(widest_isa());
}

}  // namespace pfmc::lanes
