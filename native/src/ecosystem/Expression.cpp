/// @file Expression.cpp
/// @brief The compiled expression and its evaluation: blocks of points, one elementwise loop per
/// instruction, blocks spread over threads.
#include "atoll/ecosystem/Expression.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <memory>

#include "BlockExp.h"
#include "ExpressionProgram.h"
#include "atoll/core/Noise.h"
#include "atoll/core/Random.h"

// The elementwise loops twice: for AVX2 (four doubles an instruction) and for the baseline
// (two), the one the processor runs chosen when the library loads. AVX2 without FMA: the same
// IEEE operations in the same order, so the same bits on every machine.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(__AVX2__)
#define ATOLL_BLOCK_LOOPS __attribute__((target_clones("avx2", "default")))
#define ATOLL_INLINE __attribute__((always_inline)) inline
#else
#define ATOLL_BLOCK_LOOPS
#define ATOLL_INLINE inline
#endif

namespace Atoll::ecosystem {

namespace detail {

int operandCount(Op op) {
  switch (op) {
    case Op::Neg:
    case Op::Not:
    case Op::Abs:
    case Op::Sqrt:
    case Op::Exp:
    case Op::Log:
    case Op::Floor:
      return 1;
    case Op::Clamp:
    case Op::Gauss:
    case Op::Smoothstep:
    case Op::Select:
    case Op::Noise:
    case Op::Random:
      return 3;
    default:
      return 2;
  }
}

namespace {

/// @brief The hash of random(p): the bits of the coordinates (-0 taken as +0) and the seed.
double positionHash(double x, double y, double z, std::uint64_t seed) {
  std::uint64_t h = mix64(seed ^ 0x5851f42d4c957f2dULL);
  h = mix64(h ^ std::bit_cast<std::uint64_t>(x + 0.0));
  h = mix64(h ^ std::bit_cast<std::uint64_t>(y + 0.0));
  h = mix64(h ^ std::bit_cast<std::uint64_t>(z + 0.0));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

/// @brief noise(p, scale) over a block: Atoll::valueNoise(x / scale, y / scale, seed) mapped to
/// [0, 1], the same formula, arranged so that the arithmetic vectorises: first the cells and
/// fade weights of every point, then run by run of consecutive points in the same cell (grid
/// points mostly share one with their neighbours, and hashing is most of the cost) the four
/// lattice values once and the interpolation over the run.
ATOLL_BLOCK_LOOPS void noiseBlock(double* __restrict d, const double* __restrict px, const double* __restrict py,
                                  const double* __restrict scale, std::size_t n, std::uint64_t seed) {
  auto lattice = [seed](std::int64_t i, std::int64_t j) {
    const std::uint64_t h =
        mix64(seed ^ mix64(static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL ^ mix64(static_cast<std::uint64_t>(j))));
    return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
  };
  auto fade = [](double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); };
  alignas(32) double x[kBlockSize], y[kBlockSize], fx[kBlockSize], fy[kBlockSize], u[kBlockSize], v[kBlockSize];
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = px[k] / scale[k], y[k] = py[k] / scale[k];
    fx[k] = std::floor(x[k]), fy[k] = std::floor(y[k]);
    u[k] = fade(x[k] - fx[k]), v[k] = fade(y[k] - fy[k]);
  }
  for (std::size_t k = 0; k < n;) {
    if (!(std::fabs(fx[k]) < 9.0e18 && std::fabs(fy[k]) < 9.0e18)) {  // far, infinite or nan: the plain function
      d[k] = 0.5 * valueNoise(x[k], y[k], seed) + 0.5;
      ++k;
      continue;
    }
    const double cx = fx[k], cy = fy[k];
    std::size_t end = k + 1;
    while (end < n && fx[end] == cx && fy[end] == cy) ++end;
    const auto ix = static_cast<std::int64_t>(cx), iy = static_cast<std::int64_t>(cy);
    const double a = lattice(ix, iy), b = lattice(ix + 1, iy), c = lattice(ix, iy + 1), e = lattice(ix + 1, iy + 1);
    for (std::size_t q = k; q < end; ++q)
      d[q] = 0.5 * ((a + (b - a) * u[q]) + ((c + (e - c) * u[q]) - (a + (b - a) * u[q])) * v[q]) + 0.5;
    k = end;
  }
}

// Inlined into runInstruction, so that each of its copies compiles the loops for its processor.
template <class F>
ATOLL_INLINE void unary(double* __restrict d, const double* __restrict a, std::size_t n, F f) {
  for (std::size_t i = 0; i < n; ++i) d[i] = f(a[i]);
}
template <class F>
ATOLL_INLINE void binary(double* __restrict d, const double* __restrict a, const double* __restrict b, std::size_t n, F f) {
  for (std::size_t i = 0; i < n; ++i) d[i] = f(a[i], b[i]);
}
template <class F>
ATOLL_INLINE void ternary(double* __restrict d, const double* __restrict a, const double* __restrict b,
                          const double* __restrict c, std::size_t n, F f) {
  for (std::size_t i = 0; i < n; ++i) d[i] = f(a[i], b[i], c[i]);
}

}  // namespace

ATOLL_BLOCK_LOOPS void runInstruction(const Instruction& ins, const double* const* in, double* const* out, std::size_t n,
                                      std::uint64_t seed) {
  double* d = out[ins.dst];
  const double* a = in[ins.a];
  const double* b = in[ins.b];
  const double* c = in[ins.c];
  switch (ins.op) {
    case Op::Neg:
      unary(d, a, n, [](double x) { return -x; });
      break;
    case Op::Not:
      unary(d, a, n, [](double x) { return x == 0.0 ? 1.0 : 0.0; });
      break;
    case Op::Abs:
      unary(d, a, n, [](double x) { return std::fabs(x); });
      break;
    case Op::Sqrt:
      unary(d, a, n, [](double x) { return std::sqrt(x); });
      break;
    case Op::Exp:
      unary(d, a, n, [](double x) { return blockExp(x); });
      break;
    case Op::Log:
      unary(d, a, n, [](double x) { return std::log(x); });
      break;
    case Op::Floor:
      unary(d, a, n, [](double x) { return std::floor(x); });
      break;
    case Op::Add:
      binary(d, a, b, n, [](double x, double y) { return x + y; });
      break;
    case Op::Sub:
      binary(d, a, b, n, [](double x, double y) { return x - y; });
      break;
    case Op::Mul:
      binary(d, a, b, n, [](double x, double y) { return x * y; });
      break;
    case Op::Div:
      binary(d, a, b, n, [](double x, double y) { return x / y; });
      break;
    case Op::Min:
      binary(d, a, b, n, [](double x, double y) { return y < x ? y : x; });
      break;
    case Op::Max:
      binary(d, a, b, n, [](double x, double y) { return y > x ? y : x; });
      break;
    case Op::Pow:
      binary(d, a, b, n, [](double x, double y) { return std::pow(x, y); });
      break;
    case Op::Less:
      binary(d, a, b, n, [](double x, double y) { return x < y ? 1.0 : 0.0; });
      break;
    case Op::LessEqual:
      binary(d, a, b, n, [](double x, double y) { return x <= y ? 1.0 : 0.0; });
      break;
    case Op::Greater:
      binary(d, a, b, n, [](double x, double y) { return x > y ? 1.0 : 0.0; });
      break;
    case Op::GreaterEqual:
      binary(d, a, b, n, [](double x, double y) { return x >= y ? 1.0 : 0.0; });
      break;
    case Op::Equal:
      binary(d, a, b, n, [](double x, double y) { return x == y ? 1.0 : 0.0; });
      break;
    case Op::NotEqual:
      binary(d, a, b, n, [](double x, double y) { return x != y ? 1.0 : 0.0; });
      break;
    case Op::And:
      binary(d, a, b, n, [](double x, double y) { return ((x != 0.0) & (y != 0.0)) ? 1.0 : 0.0; });
      break;
    case Op::Or:
      binary(d, a, b, n, [](double x, double y) { return ((x != 0.0) | (y != 0.0)) ? 1.0 : 0.0; });
      break;
    case Op::Step:
      binary(d, a, b, n, [](double edge, double x) { return x >= edge ? 1.0 : 0.0; });
      break;
    case Op::Clamp:
      ternary(d, a, b, c, n, [](double x, double lo, double hi) {
        const double low = x < lo ? lo : x;
        return low > hi ? hi : low;
      });
      break;
    case Op::Gauss:
      ternary(d, a, b, c, n, [](double x, double centre, double width) {
        const double t = (x - centre) / width;
        return blockExp(-(t * t) * 0.5);
      });
      break;
    case Op::Smoothstep:
      ternary(d, a, b, c, n, [](double e0, double e1, double x) {
        double t = (x - e0) / (e1 - e0);
        t = t < 0.0 ? 0.0 : t;
        t = t > 1.0 ? 1.0 : t;
        return t * t * (3.0 - 2.0 * t);
      });
      break;
    case Op::Select:
      ternary(d, a, b, c, n, [](double k, double x, double y) { return k != 0.0 ? x : y; });
      break;
    case Op::Noise:
      noiseBlock(d, a, b, c, n, seed);
      break;
    case Op::Random:
      ternary(d, a, b, c, n, [seed](double x, double y, double z) { return positionHash(x, y, z, seed); });
      break;
  }
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// Bindings

namespace {

void checkIndex(std::size_t variable, std::size_t size) {
  if (variable >= size)
    throw InputError("bindings", "variable index " + std::to_string(variable) + " out of range (there are " +
                                     std::to_string(size) + " variables)");
}

}  // namespace

Bindings::Bindings(std::size_t variableCount) : slots_(variableCount) {}

void Bindings::scalars(std::size_t variable, const double* values) {
  checkIndex(variable, slots_.size());
  slots_[variable] = Slot{};
  slots_[variable].scalars = values;
  slots_[variable].array = true;
  slots_[variable].bound = true;
}

void Bindings::vectors(std::size_t variable, const Vec3* values) {
  checkIndex(variable, slots_.size());
  slots_[variable] = Slot{};
  slots_[variable].vectors = values;
  slots_[variable].array = true;
  slots_[variable].bound = true;
}

void Bindings::constant(std::size_t variable, double value) {
  checkIndex(variable, slots_.size());
  slots_[variable] = Slot{};
  slots_[variable].scalar = value;
  slots_[variable].bound = true;
}

void Bindings::constant(std::size_t variable, const Vec3& value) {
  checkIndex(variable, slots_.size());
  slots_[variable] = Slot{};
  slots_[variable].vector = value;
  slots_[variable].bound = true;
}

// ---------------------------------------------------------------------------------------------
// Expression

struct Expression::Program : detail::ProgramData {
  explicit Program(detail::ProgramData data) : detail::ProgramData(std::move(data)) {}
};

namespace {

using detail::kBlockSize;
using detail::ProgramData;

/// @brief Throws unless every variable the program reads is bound in a way that fits its kind.
void checkBindings(const ProgramData& p, const Bindings& bindings, std::size_t count) {
  if (bindings.size() != p.variableKinds.size())
    throw InputError(p.field, "bindings for " + std::to_string(bindings.size()) + " variables, the expression has " +
                                  std::to_string(p.variableKinds.size()));
  for (std::size_t v : p.usedVariables) {
    const Bindings::Slot& slot = bindings.slot(v);
    const std::string& name = p.variableNames[v];
    if (!slot.bound) throw InputError(p.field, "variable '" + name + "' is not bound");
    const bool vector = p.variableKinds[v] == ValueKind::Vector;
    if (vector && slot.scalars) throw InputError(p.field, "variable '" + name + "' is a vector, bound to scalars");
    if (!vector && slot.vectors) throw InputError(p.field, "variable '" + name + "' is a scalar, bound to vectors");
    if (slot.array && count > 0 && !slot.scalars && !slot.vectors)
      throw InputError(p.field, "variable '" + name + "' is bound to no array");
  }
}

/// @brief The registers of one thread's share of the blocks.
class Workspace {
 public:
  Workspace(const ProgramData& p, const Bindings& bindings)
      : p_(p), bindings_(bindings), storage_(p.registerCount * kBlockSize), in_(p.registerCount), out_(p.registerCount) {
    for (std::size_t r = 0; r < p.registerCount; ++r) {
      out_[r] = storage_.data() + r * kBlockSize;
      in_[r] = out_[r];
    }
    for (const auto& k : p.constants) std::fill_n(out_[k.reg], kBlockSize, k.value);
    for (const auto& input : p.inputs) {
      const Bindings::Slot& slot = bindings.slot(input.variable);
      if (input.component < 0 && !slot.scalars) std::fill_n(out_[input.reg], kBlockSize, slot.scalar);
      if (input.component >= 0 && !slot.vectors) std::fill_n(out_[input.reg], kBlockSize, slot.vector[input.component]);
      if (input.component >= 0 && slot.vectors) {  // loaded by variable: one pass reads x, y, z together
        auto same = [&](const VectorLoad& l) { return l.variable == input.variable; };
        auto found = std::find_if(loads_.begin(), loads_.end(), same);
        if (found == loads_.end()) found = loads_.insert(loads_.end(), VectorLoad{input.variable, slot.vectors, {}});
        found->to[input.component] = out_[input.reg];
      }
    }
  }

  /// @brief Runs the program on points [first, first + n); the result registers then hold it,
  /// unless it was written to `direct` (then true; `direct` may be null).
  bool run(std::size_t first, std::size_t n, double* direct) {
    for (const auto& input : p_.inputs) {
      const Bindings::Slot& slot = bindings_.slot(input.variable);
      if (input.component < 0 && slot.scalars) in_[input.reg] = slot.scalars + first;
    }
    for (const VectorLoad& l : loads_) {
      const Vec3* v = l.from + first;
      double *x = l.to[0], *y = l.to[1], *z = l.to[2];
      switch ((x ? 1 : 0) | (y ? 2 : 0) | (z ? 4 : 0)) {
        case 1:
          deinterleave<true, false, false>(v, n, x, y, z);
          break;
        case 2:
          deinterleave<false, true, false>(v, n, x, y, z);
          break;
        case 3:
          deinterleave<true, true, false>(v, n, x, y, z);
          break;
        case 4:
          deinterleave<false, false, true>(v, n, x, y, z);
          break;
        case 5:
          deinterleave<true, false, true>(v, n, x, y, z);
          break;
        case 6:
          deinterleave<false, true, true>(v, n, x, y, z);
          break;
        default:
          deinterleave<true, true, true>(v, n, x, y, z);
          break;
      }
    }
    // The last instruction writes straight into `direct` when it makes the scalar result.
    const bool straight = direct && !p_.code.empty() && p_.code.back().dst == p_.result[0];
    const std::size_t through = p_.code.size() - (straight ? 1 : 0);
    for (std::size_t k = 0; k < through; ++k) detail::runInstruction(p_.code[k], in_.data(), out_.data(), n, p_.seed);
    if (straight) {
      double* const keep = out_[p_.code.back().dst];
      out_[p_.code.back().dst] = direct;
      detail::runInstruction(p_.code.back(), in_.data(), out_.data(), n, p_.seed);
      out_[p_.code.back().dst] = keep;
    }
    return straight;
  }

  const double* result(int component) const { return in_[p_.result[component]]; }

 private:
  // The components of one vector variable that the program reads, and their registers (null
  // for a component it does not read).
  struct VectorLoad {
    std::size_t variable;
    const Vec3* from;
    std::array<double*, 3> to;
  };

  template <bool X, bool Y, bool Z>
  static void deinterleave(const Vec3* __restrict v, std::size_t n, double* __restrict x, double* __restrict y,
                           double* __restrict z) {
    for (std::size_t i = 0; i < n; ++i) {
      if constexpr (X) x[i] = v[i].x;
      if constexpr (Y) y[i] = v[i].y;
      if constexpr (Z) z[i] = v[i].z;
    }
  }

  const ProgramData& p_;
  const Bindings& bindings_;
  std::vector<double> storage_;
  std::vector<const double*> in_;
  std::vector<double*> out_;
  std::vector<VectorLoad> loads_;
};

/// @brief Runs `store(workspace, first, n)` after each block whose result was not written to
/// `direct` + first (a scalar output array, or null), blocks in parallel.
template <class Store>
void forEachBlock(const ProgramData& p, const Bindings& bindings, std::size_t count, double* direct, Store store) {
  const std::size_t blocks = (count + kBlockSize - 1) / kBlockSize;
  auto range = [&](std::size_t b0, std::size_t b1) {
    Workspace workspace(p, bindings);
    for (std::size_t b = b0; b < b1; ++b) {
      const std::size_t first = b * kBlockSize, n = std::min(kBlockSize, count - first);
      if (!workspace.run(first, n, direct ? direct + first : nullptr)) store(workspace, first, n);
    }
  };
  if (blocks <= 1) {
    range(0, blocks);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks),
                    [&](const tbb::blocked_range<std::size_t>& r) { range(r.begin(), r.end()); });
}

}  // namespace

Expression Expression::compile(std::string_view text, const std::vector<VariableInfo>& variables, const std::string& field,
                               std::uint64_t seed, ValueKind resultKind) {
  return Expression(std::make_shared<const Program>(detail::compileProgram(text, variables, field, seed, resultKind)));
}

Expression::Expression(std::shared_ptr<const Program> program) : program_(std::move(program)) {}
Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;
Expression::Expression(const Expression&) = default;
Expression& Expression::operator=(const Expression&) = default;
Expression::~Expression() = default;

void Expression::evaluate(const Bindings& bindings, std::size_t count, double* out) const {
  const Program& p = *program_;
  if (p.kind != ValueKind::Scalar) throw InputError(p.field, "the expression gives a vector; evaluate it into Vec3 values");
  checkBindings(p, bindings, count);
  if (count == 0) return;
  if (!out) throw InputError(p.field, "no output array");
  forEachBlock(p, bindings, count, out,
               [out](const Workspace& w, std::size_t first, std::size_t n) { std::copy_n(w.result(0), n, out + first); });
}

void Expression::evaluate(const Bindings& bindings, std::size_t count, Vec3* out) const {
  const Program& p = *program_;
  if (p.kind != ValueKind::Vector) throw InputError(p.field, "the expression gives a scalar; evaluate it into double values");
  checkBindings(p, bindings, count);
  if (count == 0) return;
  if (!out) throw InputError(p.field, "no output array");
  forEachBlock(p, bindings, count, nullptr, [out](const Workspace& w, std::size_t first, std::size_t n) {
    const double *x = w.result(0), *y = w.result(1), *z = w.result(2);
    for (std::size_t i = 0; i < n; ++i) out[first + i] = Vec3(x[i], y[i], z[i]);
  });
}

ValueKind Expression::kind() const { return program_->kind; }
const std::vector<std::size_t>& Expression::usedVariables() const { return program_->usedVariables; }
const std::string& Expression::text() const { return program_->text; }

}  // namespace Atoll::ecosystem
