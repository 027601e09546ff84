#include "aero/core/trajectory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace aero {

void Trajectory::reserve(std::size_t samples) {
  reserved_ = std::max(reserved_, samples);
  if (n_ > 0) data_.reserve(reserved_ * static_cast<std::size_t>(n_));
}

void Trajectory::reserve(std::size_t samples, Eigen::Index n) {
  if (size_ == 0) n_ = n;
  reserve(samples);
}

void Trajectory::push_back(VectorConstRef x) {
  if (size_ == 0) {
    n_ = x.size();
    data_.reserve(std::max<std::size_t>(reserved_, 1) * static_cast<std::size_t>(n_));
  } else if (x.size() != n_) {
    throw std::invalid_argument(fmt::format("Trajectory: a sample of {} entries after samples of {}", x.size(), n_));
  }
  data_.insert(data_.end(), x.data(), x.data() + n_);  // VectorConstRef is contiguous (inner stride 1)
  ++size_;
}

void Trajectory::clear() {
  data_.clear();
  size_ = 0;
  n_ = 0;
}

std::vector<Vector> Trajectory::to_vectors() const {
  std::vector<Vector> out;
  out.reserve(size_);
  for (std::size_t k = 0; k < size_; ++k) out.emplace_back((*this)[k]);
  return out;
}

}  // namespace aero
