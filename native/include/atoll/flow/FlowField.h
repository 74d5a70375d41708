#pragma once
/// @file FlowField.h
/// @brief Velocity fields that carry particles (eq. 5.10): none, uniform, analytic meanders,
/// from strokes, gridded (e.g. a VDB vector grid or a fluid solver's output). Static during a run.
#include <memory>
#include <vector>

#include "atoll/core/Vec3.h"

namespace Atoll::flow {

/// @brief v_fluid(p) [m/s]. Must be safe to call from many threads at once.
class FlowField {
 public:
  virtual ~FlowField() = default;
  virtual Vec3 velocity(const Vec3& p) const = 0;
};

/// @brief The same velocity everywhere.
class UniformFlow final : public FlowField {
 public:
  explicit UniformFlow(Vec3 v) : v_(v) {}
  Vec3 velocity(const Vec3&) const override { return v_; }

 private:
  Vec3 v_;
};

}  // namespace Atoll::flow
