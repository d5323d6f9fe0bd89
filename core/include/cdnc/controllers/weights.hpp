#pragma once
// A controller's tunable parameters: the CDNC's 17 network weights or a baseline's gains.
// Fixed capacity, so a swarm of them is contiguous and copying one never allocates (the
// sample and particle loops copy them constantly).

#include <algorithm>
#include <array>
#include <cassert>
#include <initializer_list>

namespace cdnc {

//! The largest parameter count of any controller kind (the CDNC's 17).
inline constexpr int kMaxWeights = 17;

class Weights {
 public:
  Weights() = default;
  //! `count` zeros.
  explicit Weights(int count) : size_(count) { assert(count >= 0 && count <= kMaxWeights); }
  Weights(std::initializer_list<double> values) : size_(static_cast<int>(values.size())) {
    assert(values.size() <= kMaxWeights);
    std::copy(values.begin(), values.end(), values_.begin());
  }

  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  double& operator[](int i) { return values_[i]; }
  double operator[](int i) const { return values_[i]; }
  double* data() { return values_.data(); }
  const double* data() const { return values_.data(); }
  double* begin() { return values_.data(); }
  double* end() { return values_.data() + size_; }
  const double* begin() const { return values_.data(); }
  const double* end() const { return values_.data() + size_; }

  //! Appends a value; the caller keeps size() below kMaxWeights.
  void push_back(double value) {
    assert(size_ < kMaxWeights);
    values_[size_++] = value;
  }

  friend bool operator==(const Weights& a, const Weights& b) {
    return a.size_ == b.size_ && std::equal(a.begin(), a.end(), b.begin());
  }

 private:
  std::array<double, kMaxWeights> values_{};  ///< entries past size_ stay zero
  int size_ = 0;
};

}  // namespace cdnc
