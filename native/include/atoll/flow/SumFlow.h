#pragma once
/// @file SumFlow.h
/// @brief A velocity field that is the sum of others.
#include <memory>
#include <vector>

#include "atoll/flow/FlowField.h"

namespace Atoll::flow {

/// @brief The sum of several velocity fields [m/s], e.g. W = W_user + W_simulation + W_objects
/// (thesis §3.5.3). Shares ownership of the fields; safe from many threads when they are.
class SumFlow final : public FlowField {
 public:
  /// @param fields the terms (may be empty: no flow).
  /// @throws InputError naming "fields[i]" for a null term.
  explicit SumFlow(std::vector<std::shared_ptr<const FlowField>> fields);
  Vec3 velocity(const Vec3& p) const override;

 private:
  std::vector<std::shared_ptr<const FlowField>> fields_;
};

}  // namespace Atoll::flow
