// The states of a run at its output times, stored in one contiguous block: sample k is column k
// of an n × size() column-major array. A back end reserves the block once (one allocation for the
// whole run) and appends a sample per output time without allocating; readers index it like the
// std::vector<Vector> it replaces — x[k], x.back(), x.size(), range-for — and get Eigen views
// (convertible to Vector, usable as VectorConstRef), or the whole block as a matrix().
#pragma once

#include "aero/core/types.hpp"

#include <cstddef>
#include <iterator>
#include <vector>

namespace aero {

class Trajectory {
 public:
  using ConstSample = Eigen::Map<const Vector>;
  using Sample = Eigen::Map<Vector>;

  /// Iterates the samples as read-only views.
  class const_iterator {
   public:
    using iterator_category = std::random_access_iterator_tag;
    using value_type = ConstSample;
    using difference_type = std::ptrdiff_t;
    using pointer = void;
    using reference = ConstSample;
    const_iterator(const Trajectory* owner, std::size_t k) : owner_(owner), k_(k) {}
    ConstSample operator*() const { return (*owner_)[k_]; }
    const_iterator& operator++() {
      ++k_;
      return *this;
    }
    bool operator==(const const_iterator& other) const { return k_ == other.k_; }
    bool operator!=(const const_iterator& other) const { return k_ != other.k_; }

   private:
    const Trajectory* owner_;
    std::size_t k_;
  };

  /// Room for `samples` samples; the block itself is allocated by the first push_back (when the
  /// state dimension is known), or at once when it is known already.
  void reserve(std::size_t samples);
  /// Room for `samples` samples of dimension n, allocated now (when no sample is stored yet).
  void reserve(std::size_t samples, Eigen::Index n);
  /// Appends a copy of x. Every sample has the dimension of the first (std::invalid_argument
  /// otherwise). Allocation-free within the reserved room.
  void push_back(VectorConstRef x);
  void emplace_back(VectorConstRef x) { push_back(x); }
  void clear();

  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  /// State dimension n (0 before the first sample).
  [[nodiscard]] Eigen::Index dimension() const { return n_; }

  [[nodiscard]] ConstSample operator[](std::size_t k) const { return ConstSample(data_.data() + offset(k), n_); }
  [[nodiscard]] Sample operator[](std::size_t k) { return Sample(data_.data() + offset(k), n_); }
  [[nodiscard]] ConstSample front() const { return (*this)[0]; }
  [[nodiscard]] ConstSample back() const { return (*this)[size_ - 1]; }
  [[nodiscard]] Sample front() { return (*this)[0]; }
  [[nodiscard]] Sample back() { return (*this)[size_ - 1]; }
  [[nodiscard]] const_iterator begin() const { return {this, 0}; }
  [[nodiscard]] const_iterator end() const { return {this, size_}; }

  /// The n × size() block, column k = sample k.
  [[nodiscard]] Eigen::Map<const Matrix> matrix() const {
    return Eigen::Map<const Matrix>(data_.data(), n_, static_cast<Eigen::Index>(size_));
  }
  /// The samples as separate vectors (a copy), for code that wants std::vector<Vector>.
  [[nodiscard]] std::vector<Vector> to_vectors() const;

  /// Same dimension, same samples, bit for bit.
  bool operator==(const Trajectory& other) const {
    return n_ == other.n_ && size_ == other.size_ && data_ == other.data_;
  }
  bool operator!=(const Trajectory& other) const { return !(*this == other); }

 private:
  [[nodiscard]] std::size_t offset(std::size_t k) const { return k * static_cast<std::size_t>(n_); }

  std::vector<double> data_;
  Eigen::Index n_{0};
  std::size_t size_{0};
  std::size_t reserved_{0};
};

}  // namespace aero
