#include "atoll/flow/SumFlow.h"

#include <string>

#include "atoll/core/Error.h"

namespace Atoll::flow {

SumFlow::SumFlow(std::vector<std::shared_ptr<const FlowField>> fields) : fields_(std::move(fields)) {
  for (std::size_t i = 0; i < fields_.size(); ++i)
    if (!fields_[i]) throw InputError("fields[" + std::to_string(i) + "]", "is null");
}

Vec3 SumFlow::velocity(const Vec3& p) const {
  Vec3 v(0.0);
  for (const auto& f : fields_) v += f->velocity(p);
  return v;
}

}  // namespace Atoll::flow
