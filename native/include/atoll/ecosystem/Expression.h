#pragma once
/// @file Expression.h
/// @brief The expressions an expert writes for an environmental object's fitness ω and skeleton
/// fitting Γ (thesis §3.4), compiled once and evaluated over many points at a time.
///
/// The language: numbers, variables, + - * / (scalars and vectors), unary -, comparisons
/// < <= > >= == != (1 or 0), logic and / or / not (also && || !), `c ? a : b`, parentheses,
/// component access v.x v.y v.z, and the functions
///   min max clamp(x, lo, hi) abs pow sqrt exp log floor
///   gauss(x, centre, width)      exp(-((x - centre) / width)^2 / 2), a bump of height 1
///   smoothstep(e0, e1, x)        Hermite step from 0 (x <= e0) to 1 (x >= e1)
///   step(edge, x)                1 where x >= edge, else 0
///   noise(p) noise(p, scale)     smooth value noise of a position in [0, 1] (scale in metres)
///   random(p)                    a hash of a position in [0, 1), the same for the same point
///   vec(x, y, z)  dot(u, v)  length(v)  normalize(v)
/// Values are scalars or 3D vectors (a planar vector has z = 0). Types are checked at compile
/// time: `slope + normal` is an error naming its column.
///
/// Kinds: + - need two scalars or two vectors; * a scalar with a scalar or a vector; / a scalar
/// or a vector divided by a scalar; unary - either. Comparisons, logic, `?` conditions and the
/// scalar functions take scalars only; v.x v.y v.z, noise, random, dot, length, normalize take
/// vectors (noise reads x and y, random x, y and z).
/// Precedence, loosest first: `c ? a : b` (right-associative), or, and, == !=, < <= > >=
/// (comparisons do not chain: `a < b < c` is an error), + -, * /, unary - ! not, then v.x and
/// calls. `not` binds like unary minus: write `not (depth > 5)`.
/// Numbers: 2, 2.5, .5, 1e-3 (a point is always the decimal separator).
/// Arithmetic is IEEE double: 1 / 0 is inf, 0 / 0, log(-1), sqrt(-1) are nan, log(0) is -inf,
/// and these flow on (nan compares false, `==` is exact; a nan is "true" for and / or / not / ?).
/// min(a, b) and max(a, b) give a when either is nan; smoothstep with e0 == e1 gives nan at
/// x == e0; normalize of a zero vector gives nan. Both branches of `?` are evaluated.
/// noise(p, scale) = (Atoll::valueNoise(p.x / scale, p.y / scale, seed) + 1) / 2, scale 1 m by
/// default; random(p) hashes the bits of p.x, p.y, p.z (-0 as +0) with the seed. Constant
/// subexpressions are computed once, at compile time, by the same code as at run time.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "atoll/core/Error.h"
#include "atoll/core/Vec3.h"

namespace Atoll::ecosystem {

/// @brief What a value is.
enum class ValueKind { Scalar, Vector };

/// @brief A variable an expression may name, and its kind.
struct VariableInfo {
  std::string name;
  ValueKind kind = ValueKind::Scalar;
};

/// @brief A compile error: the field (e.g. "types.coral.fitness") and the 1-based column.
class ExpressionError : public InputError {
 public:
  ExpressionError(std::string field, int column, const std::string& what)
      : InputError(std::move(field), "column " + std::to_string(column) + ": " + what), column_(column) {}
  int column() const noexcept { return column_; }

 private:
  int column_;
};

/// @brief Where the values of the variables come from for one evaluation of `count` points:
/// per variable (in the order of the `variables` given to compile()), an array of `count`
/// values (scalars: double; vectors: Vec3), or one value shared by every point (constant).
/// Arrays are not copied: they must outlive the evaluations. Methods throw InputError for a
/// variable index out of range.
class Bindings {
 public:
  explicit Bindings(std::size_t variableCount);
  void scalars(std::size_t variable, const double* values);  ///< count values
  void vectors(std::size_t variable, const Vec3* values);    ///< count values
  void constant(std::size_t variable, double value);
  void constant(std::size_t variable, const Vec3& value);

  struct Slot {
    const double* scalars = nullptr;
    const Vec3* vectors = nullptr;
    double scalar = 0.0;
    Vec3 vector{0.0};
    bool array = false;  ///< bound to an array (scalars or vectors), rather than a constant
    bool bound = false;
  };
  const Slot& slot(std::size_t variable) const { return slots_[variable]; }
  std::size_t size() const { return slots_.size(); }

 private:
  std::vector<Slot> slots_;
};

/// @brief A compiled expression. Immutable and safe to evaluate from many threads at once; copies
/// share the compiled program. A moved-from expression may only be assigned to or destroyed.
class Expression {
 public:
  /// @brief Compiles `text`. `variables`: the names it may use, with their kinds (their index is
  /// the binding's index). `field`: where the text comes from, for errors. `seed`: of noise and
  /// random. The result must be a scalar unless `resultKind` says otherwise.
  /// @throws ExpressionError naming field and column: syntax errors, unknown variables or
  /// functions (with the closest known name), wrong argument counts, kind mismatches.
  static Expression compile(std::string_view text, const std::vector<VariableInfo>& variables, const std::string& field,
                            std::uint64_t seed = 0, ValueKind resultKind = ValueKind::Scalar);

  /// @brief Evaluates at `count` points: out[i] for point i (scalar result). Every variable the
  /// expression uses must be bound, and with its kind (InputError naming the variable otherwise);
  /// unused ones need not be. Parallel over blocks of points; the same values whatever the
  /// thread count. @throws InputError also when the expression gives a vector.
  void evaluate(const Bindings& bindings, std::size_t count, double* out) const;
  /// @brief The same for a vector result. @throws InputError when the expression gives a scalar.
  void evaluate(const Bindings& bindings, std::size_t count, Vec3* out) const;

  /// @brief The kind of the result.
  ValueKind kind() const;
  /// @brief Indices (into the compile() variables) of the variables the expression reads.
  const std::vector<std::size_t>& usedVariables() const;
  /// @brief The text it was compiled from.
  const std::string& text() const;

  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;
  Expression(const Expression&);
  Expression& operator=(const Expression&);
  ~Expression();

 private:
  struct Program;
  explicit Expression(std::shared_ptr<const Program> program);
  std::shared_ptr<const Program> program_;
};

}  // namespace Atoll::ecosystem
