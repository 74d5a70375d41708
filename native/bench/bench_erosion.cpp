// Erosion speed (performance budget: every Table 5.1 preset at its listed size <= 1 s; the
// 500x500x50 multi-phenomena scene <= 1.5 s; height-field particle steps >= 20 M/s at 1024^2).
// Run: build/bin/atoll_bench --benchmark_filter=Erosion --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <nlohmann/json.hpp>
#include <string>

#include "atoll/erosion/Emitters.h"
#include "atoll/erosion/InitialTerrains.h"
#include "atoll/pipeline/SceneRun.h"
#include "atoll/terrain/HeightFieldTerrain.h"

namespace {

const char* kPresets[] = {"rain",  "coastal", "meanders", "river",      "landslide", "volcano",
                          "karst", "tunnel",  "wind",     "underwater", "multi"};

void ErosionPreset(benchmark::State& state) {
  const std::string name = kPresets[state.range(0)];
  const std::string scene = nlohmann::json{{"erosion", {{"preset", name}}}}.dump();
  std::uint64_t steps = 0, contacts = 0;
  for (auto _ : state) {
    const auto outcome = Atoll::pipeline::runErosionScene(scene);
    steps += outcome.report.steps;
    contacts += outcome.report.contacts;
    benchmark::DoNotOptimize(outcome.report.volumeAfter);
  }
  state.SetLabel(name);
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["contacts/s"] = benchmark::Counter(static_cast<double>(contacts), benchmark::Counter::kIsRate);
}

// Rain on a 1024^2 height field: particle steps per second, by thread count.
void ErosionHeightFieldSteps(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(1)));
  const nlohmann::json scene = {{"erosion",
                                 {{"preset", "rain"},
                                  {"particles", state.range(0)},
                                  {"iterations", 1},
                                  {"terrain", {{"cells", {1024, 1024}}, {"cell_size", 2.0}}}}}};
  const std::string text = scene.dump();
  std::uint64_t steps = 0, contacts = 0;
  for (auto _ : state) {
    const auto outcome = Atoll::pipeline::runErosionScene(text);
    steps += outcome.report.steps;
    contacts += outcome.report.contacts;
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["contacts/s"] = benchmark::Counter(static_cast<double>(contacts), benchmark::Counter::kIsRate);
  state.counters["threads"] = static_cast<double>(state.range(1));
}

// The particle loop alone on a 1024^2 height field (terrain built once, outside the timing).
// args: threads, resolution (samples per side), particles
void ErosionParticleLoop(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const int n = static_cast<int>(state.range(1));
  const double cell = 2048.0 / n;
  Atoll::terrain::HeightFieldTerrain ground(Atoll::erosion::initialHeightField("mountains", n, n, cell, 0));
  Atoll::erosion::RainEmitterParams rain;
  rain.area = {{0.0, 0.0}, {(n - 1) * cell, (n - 1) * cell}};
  rain.altitude = 700.0;
  const Atoll::erosion::RainEmitter emitter(rain);
  Atoll::erosion::ErosionParams p;
  p.particle.radius = 2.0;
  p.particle.erosionFactor = 0.5;
  p.particlesPerIteration = static_cast<int>(state.range(2));
  p.iterations = 1;
  std::uint64_t steps = 0;
  for (auto _ : state) steps += Atoll::erosion::erode(ground, p, emitter).steps;
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["threads"] = static_cast<double>(state.range(0));
}

// Rain on the Table 5.1 rain terrain as a closed triangle mesh (Embree queries, vertex moves):
// the same scene as ErosionPreset/0 in the "mesh" representation. args: threads
void ErosionMeshRain(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const std::string scene = R"({"erosion": {"preset": "rain", "terrain": {"representation": "mesh"}}})";
  std::uint64_t steps = 0;
  for (auto _ : state) {
    const auto outcome = Atoll::pipeline::runErosionScene(scene);
    steps += outcome.report.steps;
    benchmark::DoNotOptimize(outcome.report.volumeAfter);
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["threads"] = static_cast<double>(state.range(0));
}

}  // namespace

BENCHMARK(ErosionMeshRain)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(ErosionParticleLoop)
    ->ArgsProduct({{1, 2}, {1024}, {20000}})
    ->ArgsProduct({{2}, {256, 512, 1024, 2048}, {5000}})
    ->ArgsProduct({{2}, {1024}, {2500, 10000, 40000}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(ErosionPreset)->DenseRange(0, 10)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(ErosionHeightFieldSteps)
    ->ArgsProduct({{1000, 4000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
