#pragma once
// Which instruction set the batch kernels run on. The default build targets any x86-64 and
// picks the widest path the CPU has when a run starts; every path gives the same numbers bit
// for bit, so choosing one only changes the speed (tests force each in turn).

#include <optional>
#include <string_view>

namespace cdnc {

enum class SimdPath {
  automatic, ///< the widest this CPU supports
  scalar,    ///< one particle at a time (the reference the others must match)
  sse2,      ///< 2 lanes in a 128-bit register (every x86-64)
  avx2,      ///< 4 lanes in one 256-bit register
  avx512,    ///< 4 lanes in 256-bit registers, with AVX-512's 32 of them
};

inline constexpr SimdPath kSimdPaths[] = {SimdPath::scalar, SimdPath::sse2, SimdPath::avx2,
                                          SimdPath::avx512};

//! Whether this CPU (and build) can run `path`; automatic and scalar always can.
bool simd_supported(SimdPath path);

//! `path`, or for automatic the widest supported one.
SimdPath resolve_simd(SimdPath path);

//! resolve_simd(path) if this CPU can run it; throws std::invalid_argument if not.
SimdPath supported_simd(SimdPath path);

//! Particles a kernel call evaluates at once (automatic resolved first).
int simd_lanes(SimdPath path);

std::string_view to_string(SimdPath path);
std::optional<SimdPath> parse_simd_path(std::string_view name);

}  // namespace cdnc
