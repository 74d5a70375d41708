// One ecosystem iteration with 500 objects on a 256^2 environment (performance budget: <= 50 ms).
// Run: build/bin/atoll_bench --benchmark_filter=EcosystemIteration --benchmark_repetitions=5
// --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>

#include "atoll/core/Random.h"
#include "atoll/ecosystem/Ecosystem.h"

namespace {

using namespace Atoll;
using namespace Atoll::ecosystem;

// A round island on 256 x 256 samples of 4 m, its shore at 400 m from the centre.
Grid<float> island() {
  const int n = 256;
  Grid<float> h(GridGeometry{n, n, {0.0, 0.0}, {4.0, 4.0}});
  const Vec2 c{510.0, 510.0};
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) h(i, j) = static_cast<float>(40.0 - 0.1 * Atoll::length(h.geometry().position(i, j) - c));
  }
  return h;
}

ObjectTypeDefinition pointType(const std::string& name, const std::string& fitness, const std::string& material) {
  ObjectTypeDefinition t;
  t.name = name;
  t.skeleton = SkeletonKind::Point;
  t.fitness = fitness;
  t.survivalThreshold = 0.0;  // every object placed lives: the timing is of 500 objects
  t.targetSize = 3.0;
  t.exchangeRadius = 6.0;
  t.deposition.push_back({material, 0.5});
  t.heightFunction = CoarseHeight{CoarseShape::Dome, HeightCategory::Surface, 1.0, 3.0};
  t.currents = CurrentModifier{CurrentEffect::Scale, 5.0, 0.05};
  return t;
}

Definitions reef() {
  Definitions d;
  d.materials.push_back({"sand", "", 2.0, 0.05, 0.5, 0.2, 1.0});
  d.materials.push_back({"limestone", "", 1.0, 0.05, 0.1, 0.0, 1.0});
  d.materials.push_back({"nutrients", "", 5.0, 0.1, 1.0, 0.0, 1.0});
  d.types.push_back(pointType("coral", "gauss(depth, 10, 6) * (1 - smoothstep(0.5, 2, sand))", "limestone"));
  d.types.push_back(pointType("colony", "gauss(depth, 6, 4) * smoothstep(0, 1, limestone)", "sand"));
  d.types.push_back(pointType("rock", "smoothstep(0.1, 0.5, slope) * (0.5 + 0.5 * noise(p, 40))", "sand"));
  d.types.push_back(pointType("algae", "gauss(depth, 3, 3) * smoothstep(0, 1, nutrients)", "nutrients"));
  d.types.push_back(pointType("tree", "smoothstep(1, 5, -depth) * (1 - smoothstep(0, 50, distance_tree) * 0.5)", "nutrients"));
  return d;
}

void EcosystemIteration(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  EcosystemSettings s;
  s.spawnsPerType = 1;
  Ecosystem eco(compileDefinitions(reef(), 7), island(), 0.0, s);
  // 500 objects scattered over the island's slopes (deterministic draws), then one iteration
  // to settle them; the benchmark times the iterations after that.
  RandomStream random(11, 0, 0);
  for (int k = 0; k < 500; ++k) {
    const double a = random.uniform(0.0, 6.283185307179586), r = random.uniform(100.0, 450.0);
    eco.addObject(k % 5, Skeleton{SkeletonKind::Point, {{510.0 + r * std::cos(a), 510.0 + r * std::sin(a)}}}, false);
  }
  eco.iterate();
  double steps = 0.0;
  for (auto _ : state) {
    const IterationReport r = eco.iterate();
    for (const TransportReport& t : r.materials) steps += t.steps;
    benchmark::DoNotOptimize(r.alive);
  }
  state.counters["objects"] = static_cast<double>(eco.objects().size());
  state.counters["transport steps"] = benchmark::Counter(steps, benchmark::Counter::kAvgIterations);
}

}  // namespace

BENCHMARK(EcosystemIteration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
