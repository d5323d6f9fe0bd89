#pragma once
// L doubles processed as one: the structure-of-arrays lane type the batch kernels compute with,
// and the few functions they need on it. GCC/Clang vector types rather than Eigen arrays: their
// width follows the target attribute of the function they are inlined into, so one kernel
// compiles to SSE2, AVX2 or AVX-512 code in one binary and is picked at run time (Eigen fixes its
// packets when the translation unit is compiled, by -m flags, and its unrolled scalar fallback
// did not vectorise at all: 0 ymm instructions from GCC 12 in an AVX2 function).
//
// Every function here does the same IEEE operations in every lane, in the same order, with no
// fused multiply-add (core builds with -ffp-contract=off), so a lane's result does not depend
// on L or on the instruction set: one lane (L = 1) is the scalar reference path.

#include <cmath>
#include <cstdint>
#include <cstring>


// Everything a kernel calls must be inlined into its target-specific caller: an out-of-line
// copy would be compiled once, for one instruction set, and shared by all.
#define CDNC_LANES_INLINE inline __attribute__((always_inline))

namespace cdnc::lanes {

template <int L>
struct Types {
  typedef double Real __attribute__((vector_size(8 * L)));
  typedef std::int64_t Mask __attribute__((vector_size(8 * L)));  ///< all ones (true) or zero
};
template <int L>
using Real = typename Types<L>::Real;
template <int L>
using Mask = typename Types<L>::Mask;

template <int L>
CDNC_LANES_INLINE Real<L> broadcast(double value) {
  return Real<L>{} + value;
}

template <int L>
CDNC_LANES_INLINE Real<L> select(Mask<L> m, Real<L> if_true, Real<L> if_false) {
  return m ? if_true : if_false;
}

//! Whether any lane of the mask is set: halves folded together by shuffles, which compile to a
//! few vector instructions where extracting every lane took one scalar move each.
template <int L>
CDNC_LANES_INLINE bool any(Mask<L> m) {
  if constexpr (L == 8) {
    m |= __builtin_shufflevector(m, m, 4, 5, 6, 7, 0, 1, 2, 3);
    m |= __builtin_shufflevector(m, m, 2, 3, 0, 1, 6, 7, 4, 5);
    m |= __builtin_shufflevector(m, m, 1, 0, 3, 2, 5, 4, 7, 6);
  } else if constexpr (L == 4) {
    m |= __builtin_shufflevector(m, m, 2, 3, 0, 1);
    m |= __builtin_shufflevector(m, m, 1, 0, 3, 2);
  } else if constexpr (L == 2) {
    m |= __builtin_shufflevector(m, m, 1, 0);
  } else {
    static_assert(L == 1, "lanes come in 1, 2, 4 or 8");
  }
  return m[0] != 0;
}

//! Whether every lane of the mask is set.
template <int L>
CDNC_LANES_INLINE bool all(Mask<L> m) {
  return !any<L>(~m);
}

//! Reinterprets the bits (no conversion).
template <int L>
CDNC_LANES_INLINE Mask<L> bits_of(Real<L> x) {
  Mask<L> m;
  std::memcpy(&m, &x, sizeof m);
  return m;
}
template <int L>
CDNC_LANES_INLINE Real<L> real_of(Mask<L> m) {
  Real<L> x;
  std::memcpy(&x, &m, sizeof x);
  return x;
}

//! |x| by clearing the sign bit (one instruction).
template <int L>
CDNC_LANES_INLINE Real<L> abs(Real<L> x) {
  return real_of<L>(bits_of<L>(x) & 0x7fffffffffffffff);
}

//! std::clamp(x, lo, hi) lane by lane, NaN passing through as it does there.
template <int L>
CDNC_LANES_INLINE Real<L> clamp(Real<L> x, double lo, double hi) {
  return x < lo ? broadcast<L>(lo) : (hi < x ? broadcast<L>(hi) : x);
}

//! std::fmin/fmax of prediction.cpp's clamp: the limit wins over NaN.
template <int L>
CDNC_LANES_INLINE Real<L> fclamp(Real<L> x, double lo, double hi) {
  const Real<L> below = x < hi ? x : broadcast<L>(hi);
  return below > lo ? below : broadcast<L>(lo);
}

template <int L>
CDNC_LANES_INLINE Mask<L> is_finite(Real<L> x) {
  return (x - x) == 0;  // inf − inf and NaN − NaN are NaN
}

inline constexpr double kRoundMagic = 0x1.8p52;  ///< x + it − it rounds x to an integer (|x| < 2^51)

//! std::ceil for every finite x (±0 aside), without the library.
template <int L>
CDNC_LANES_INLINE Real<L> ceil(Real<L> x) {
  // |x| + 2^52 − 2^52 rounds |x| < 2^52 to an integer; from 2^52 on every double is one.
  const Real<L> magnitude = abs<L>(x);
  const Real<L> rounded = (magnitude + 0x1p52) - 0x1p52;
  const Real<L> nearest = x < 0 ? -rounded : rounded;
  const Real<L> up = nearest < x ? nearest + 1.0 : nearest;
  return magnitude < 0x1p52 ? up : x;
}

//! e^(−a) for 0 ≤ a ≤ 40 to about 1 ulp: 2^n e^r with a Cody–Waite reduction and the Taylor
//! polynomial of degree 13 (|r| ≤ ln 2 / 2, remainder < 1e-17), evaluated by Estrin's scheme:
//! four dependent multiply-adds deep rather than Horner's thirteen, since the network waits on
//! it every sample.
template <int L>
CDNC_LANES_INLINE Real<L> exp_minus(Real<L> a) {
  constexpr double kLog2e = 1.4426950408889634;
  constexpr double kLn2Hi = 0x1.62e42fee00000p-1;  // ln 2 in 32 bits: n · kLn2Hi is exact
  constexpr double kLn2Lo = 0x1.a39ef35793c76p-33;
  const Real<L> shifted = -a * kLog2e + kRoundMagic;
  const Real<L> n = shifted - kRoundMagic;
  const Real<L> r = (-a - n * kLn2Hi) - n * kLn2Lo;
  const Real<L> r2 = r * r;
  const Real<L> r4 = r2 * r2;
  const Real<L> r8 = r4 * r4;
  // c_i = 1/i!, paired as c_i + c_(i+1) r.
  const Real<L> p01 = 1.0 + r;
  const Real<L> p23 = 1.0 / 2 + r * (1.0 / 6);
  const Real<L> p45 = 1.0 / 24 + r * (1.0 / 120);
  const Real<L> p67 = 1.0 / 720 + r * (1.0 / 5040);
  const Real<L> p89 = 1.0 / 40320 + r * (1.0 / 362880);
  const Real<L> p1011 = 1.0 / 3628800 + r * (1.0 / 39916800);
  const Real<L> p1213 = 1.0 / 479001600 + r * (1.0 / 6227020800);
  const Real<L> low = (p01 + p23 * r2) + (p45 + p67 * r2) * r4;
  const Real<L> high = (p89 + p1011 * r2) + p1213 * r4;
  const Real<L> p = low + high * r8;
  // n is in [−58, 0]: 2^n is a normal number whose exponent field is n + 1023.
  const Mask<L> exponent = bits_of<L>(shifted) - bits_of<L>(broadcast<L>(kRoundMagic));
  return p * real_of<L>((exponent + 1023) << 52);
}

//! The bipolar sigmoid 2/(1 + e^(−x)) − 1 = tanh(x/2) (eqs. 14–16) as (1 − e^(−|x|)) /
//! (1 + e^(−|x|)) with the sign of x; within ~2e-16 of std::tanh(x/2), and exactly ±1 once
//! |x| ≥ 40. NaN stays NaN.
template <int L>
CDNC_LANES_INLINE Real<L> bipolar_sigmoid(Real<L> x) {
  const Real<L> a = abs<L>(x);
  const Real<L> t = exp_minus<L>(a < 40.0 ? a : broadcast<L>(40.0));
  const Real<L> q = (1.0 - t) / (1.0 + t);
  const Real<L> magnitude = a == a ? q : a;  // NaN in, NaN out
  return x < 0 ? -magnitude : magnitude;
}

//! std::sqrt lane by lane (correctly rounded, so the same in every lane and path).
template <int L>
CDNC_LANES_INLINE Real<L> sqrt(Real<L> x) {
  Real<L> root;
  for (int l = 0; l < L; ++l) root[l] = std::sqrt(x[l]);
  return root;
}

//! sin x and cos x for |x| ≤ π (a wrapped heading error) to within 2e-15: Taylor polynomials
//! at x/8 (|x/8| ≤ 0.4, remainders below 1e-18), then three angle doublings.
template <int L>
CDNC_LANES_INLINE void sincos_wrapped(Real<L> x, Real<L>& sin, Real<L>& cos) {
  const Real<L> y = x * 0.125;
  const Real<L> z = y * y;
  Real<L> s = y * (1 + z * (-1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 + z * (-1.0 / 39916800 + z * (1.0 / 6227020800)))))));
  Real<L> c = 1 + z * (-0.5 + z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (-1.0 / 3628800 + z * (1.0 / 479001600 + z * (-1.0 / 87178291200)))))));
  for (int doubling = 0; doubling < 3; ++doubling) {
    const Real<L> s2 = 2 * s * c;
    c = c * c - s * s;
    s = s2;
  }
  sin = s;
  cos = c;
}

}  // namespace cdnc::lanes
