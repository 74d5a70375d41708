#include "atoll/erosion/ErosionRun.h"

#include "atoll/core/Error.h"
#include "atoll/mesh/IsoSurface.h"

namespace Atoll::erosion {
namespace {

// A flow field that can be rebuilt between iterations, as the terrain it depends on changes.
class RefreshedFlow final : public FlowField {
 public:
  Vec3 velocity(const Vec3& p) const override { return inner_ ? inner_->velocity(p) : Vec3(0.0); }
  void reset(std::unique_ptr<FlowField> inner) { inner_ = std::move(inner); }

 private:
  std::unique_ptr<FlowField> inner_;
};

}  // namespace

void runErosion(ErosionSetup& setup, ErosionOutcome& out, JobControl* job) {
  if (!setup.ground || !setup.emitter) throw InputError("erosion", "the run has no terrain or no emitter");
  RefreshedFlow air, water;
  air.reset(std::move(setup.air.flow));
  water.reset(std::move(setup.water.flow));
  int refreshes = 0;
  auto refresh = [&](int iteration) {
    if (iteration == 0) return;
    for (auto [medium, flow] : {std::pair{&setup.air, &air}, std::pair{&setup.water, &water}}) {
      if (medium->refreshEvery > 0 && iteration % medium->refreshEvery == 0 && medium->rebuild) {
        flow->reset(medium->rebuild());
        ++refreshes;
      }
    }
  };
  out.report = erode(*setup.ground, setup.params, *setup.emitter, &air, &water, job, refresh);
  out.flowRefreshes = refreshes;

  terrain::TerrainState s = setup.ground->state(setup.voxels);
  out.height = std::move(s.height);
  out.erosion = std::move(s.erosion);
  out.deposition = std::move(s.deposition);
  out.density = std::move(s.density);
  out.voxelErosion = std::move(s.voxelErosion);
  out.voxelDeposition = std::move(s.voxelDeposition);
  out.voxelMaterial = std::move(s.voxelMaterial);
  if (s.mesh) {
    out.mesh = std::move(*s.mesh);
    out.vertexErosion = std::move(s.vertexErosion);
    out.vertexDeposition = std::move(s.vertexDeposition);
  } else if (out.height) {
    out.mesh = heightFieldMesh(*out.height);
  } else if (out.density) {
    out.mesh = mesh::densityIsosurface(*out.density, 0.5);
  }
}

}  // namespace Atoll::erosion
