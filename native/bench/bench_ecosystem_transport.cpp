// Run: build/bin/atoll_bench --benchmark_filter=Transport --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Environmental material transport (thesis §3.5.1) to its steady state on the 256^2 grid of an
// ecosystem iteration: cells of 10 m, D = 50 m^2/s, k = 0.1 /s, a current of 1 m/s, hills the
// material slides down, a few Gaussian sources and an absorber.
#include <benchmark/benchmark.h>

#include <cmath>

#include "atoll/core/Grid.h"
#include "atoll/ecosystem/MaterialTransport.h"

namespace {

using Atoll::Grid;
using Atoll::GridGeometry;
using Atoll::Vec2;
using namespace Atoll::ecosystem;

struct TransportScene {
  GridGeometry g{256, 256, {0.0, 0.0}, {10.0, 10.0}};
  MaterialProperties material{0.2, 0.8, 50.0, 0.1};
  Grid<Vec2> warp;
  Grid<double> source{g, 0.0};

  TransportScene() {
    Grid<float> heights(g);
    Grid<Vec2> currents(g);
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Vec2 p = g.position(i, j);
        heights(i, j) = static_cast<float>(30.0 * std::sin(p.x / 300.0) * std::cos(p.y / 400.0));
        const double turn = 0.6 * std::sin(p.y / 700.0);
        currents(i, j) = {std::cos(turn), std::sin(turn)};  // 1 m/s
      }
    warp = materialWarp(heights, &currents, material);
    addGaussian(source, {600.0, 700.0}, 40.0, 200.0);
    addGaussian(source, {1500.0, 1200.0}, 60.0, 150.0);
    addGaussian(source, {900.0, 1900.0}, 30.0, 80.0);
    addGaussian(source, {2000.0, 600.0}, 50.0, 120.0);
    addGaussian(source, {1300.0, 1500.0}, 40.0, -30.0);  // an absorber
  }
};

// From an empty field to the steady state.
void TransportSteadyState256(benchmark::State& state) {
  const TransportScene scene;
  Grid<double> field(scene.g, 0.0);
  double steps = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    field.values().assign(field.size(), 0.0);
    state.ResumeTiming();
    const TransportReport report = transportToSteadyState(field, scene.source, scene.warp, scene.material);
    steps = report.steps;
    benchmark::DoNotOptimize(field.data());
  }
  state.counters["steps"] = steps;
  state.counters["cells/s"] = benchmark::Counter(
      steps * static_cast<double>(scene.g.count()) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK(TransportSteadyState256)->Unit(benchmark::kMillisecond);

}  // namespace
