// Run: build/bin/atoll_bench --benchmark_filter=SkeletonField --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Skeleton fields of one ecosystem iteration (budget: the whole iteration <= 50 ms with ~500
// objects on 256^2): distance_T / direction_T / inside_T for 10 object types, the Gaussian
// deposition weights of every object, and the height modifiers of every object.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>
#include <utility>
#include <vector>

#include "atoll/ecosystem/HeightModifiers.h"
#include "atoll/ecosystem/SkeletonFields.h"

namespace {

using namespace Atoll;
using namespace Atoll::ecosystem;

constexpr int kTypes = 10;

struct Scene {
  GridGeometry grid;
  std::vector<Skeleton> objects;  ///< object k has type k % kTypes
};

/// 500 objects on a 256^2 grid of 2 m cells: half points (colonies), half curves of 6 points
/// with ~10 m segments (reefs), one lagoon region per type.
Scene makeScene() {
  Scene s;
  s.grid.nx = s.grid.ny = 256;
  s.grid.cellSize = {2.0, 2.0};
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 510.0), step(-10.0, 10.0);
  for (int k = 0; k < 500; ++k) {
    Skeleton sk{k % 2 ? SkeletonKind::Curve : SkeletonKind::Point, {{u(rng), u(rng)}}};
    if (k % 2) {
      for (int m = 0; m < 5; ++m) sk.points.push_back(sk.points.back() + Vec2{step(rng) + 0.01, step(rng)});
    }
    if (k >= 490) {  // one region per type
      const Vec2 c = sk.points.front();
      sk = {SkeletonKind::Region, {c, c + Vec2{30, 0}, c + Vec2{35, 25}, c + Vec2{5, 30}}};
    }
    s.objects.push_back(std::move(sk));
  }
  return s;
}

std::vector<std::vector<const Skeleton*>> byType(const Scene& s) {
  std::vector<std::vector<const Skeleton*>> types(kTypes);
  for (std::size_t k = 0; k < s.objects.size(); ++k) types[k % kTypes].push_back(&s.objects[k]);
  return types;
}

void SkeletonFieldDistances10Types(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const Scene scene = makeScene();
  const auto types = byType(scene);
  for (auto _ : state) {
    for (const auto& t : types) {
      SkeletonField f = skeletonField(scene.grid, t);
      benchmark::DoNotOptimize(f.distance.data());
    }
  }
  state.counters["threads"] = static_cast<double>(state.range(0));
}

void SkeletonFieldDeposition500(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const Scene scene = makeScene();
  Grid<double> weights(scene.grid, 0.0);
  for (auto _ : state) {
    for (const Skeleton& s : scene.objects) addDepositionWeights(weights, s, 4.0, 1.0);
    benchmark::DoNotOptimize(weights.data());
  }
}

void SkeletonFieldHeightModifiers500(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const Scene scene = makeScene();
  std::vector<std::pair<const Skeleton*, CoarseHeight>> objects;
  for (std::size_t k = 0; k < scene.objects.size(); ++k) {
    const CoarseShape shape = scene.objects[k].kind == SkeletonKind::Point   ? CoarseShape::Dome
                              : scene.objects[k].kind == SkeletonKind::Curve ? CoarseShape::Cylinder
                                                                             : CoarseShape::Plateau;
    objects.push_back({&scene.objects[k], {shape, static_cast<HeightCategory>(k % 3), 2.0, 8.0}});
  }
  const Grid<float> base(scene.grid, -10.0f);
  for (auto _ : state) {
    Grid<float> h = modifiedHeights(base, 0.0, objects);
    benchmark::DoNotOptimize(h.data());
  }
}

/// Everything one iteration needs from this module.
void SkeletonFieldIteration(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const Scene scene = makeScene();
  const auto types = byType(scene);
  Grid<double> weights(scene.grid, 0.0);
  for (auto _ : state) {
    for (const auto& t : types) {
      SkeletonField f = skeletonField(scene.grid, t);
      benchmark::DoNotOptimize(f.distance.data());
    }
    for (const Skeleton& s : scene.objects) addDepositionWeights(weights, s, 4.0, 1.0);
    benchmark::DoNotOptimize(weights.data());
  }
}

}  // namespace

BENCHMARK(SkeletonFieldDistances10Types)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(SkeletonFieldDeposition500)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(SkeletonFieldHeightModifiers500)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(SkeletonFieldIteration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
