// Ecosystem speed (performance budget: a realistic fitness ω over a 512 x 512 grid <= 2 ms).
// Run: build/bin/atoll_bench --benchmark_filter=Expression
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "atoll/ecosystem/Expression.h"

namespace {

using Atoll::Vec3;
using namespace Atoll::ecosystem;

/// A coral-like fitness: a preferred depth, enough sand, gentle slopes, and some noise at 50 m.
void BM_ExpressionGrid512(benchmark::State& state) {
  const int size = 512;
  const std::size_t count = static_cast<std::size_t>(size) * size;
  std::vector<double> depth(count), sand(count), slope(count), out(count);
  std::vector<Vec3> p(count);
  for (int j = 0; j < size; ++j) {
    for (int i = 0; i < size; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * size + i;
      p[k] = Vec3(i * 1.0, j * 1.0, 0.0);
      depth[k] = 10.0 + 8.0 * std::sin(i * 0.02) * std::cos(j * 0.03);
      sand[k] = 0.5 + 0.5 * std::sin(i * 0.05 + j * 0.01);
      slope[k] = 0.5 + 0.4 * std::cos(i * 0.013 - j * 0.027);
    }
  }
  const std::vector<VariableInfo> variables = {
      {"depth", ValueKind::Scalar}, {"sand", ValueKind::Scalar}, {"slope", ValueKind::Scalar}, {"p", ValueKind::Vector}};
  const Expression fitness = Expression::compile(
      "gauss(depth, 5, 3) * smoothstep(0.2, 0.6, sand) * (1 - slope) + 0.1 * noise(p, 50)", variables, "types.coral.fitness", 1);
  Bindings bindings(variables.size());
  bindings.scalars(0, depth.data());
  bindings.scalars(1, sand.data());
  bindings.scalars(2, slope.data());
  bindings.vectors(3, p.data());
  for (auto _ : state) {
    fitness.evaluate(bindings, count, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(count));
}

}  // namespace

BENCHMARK(BM_ExpressionGrid512)->Unit(benchmark::kMillisecond);
