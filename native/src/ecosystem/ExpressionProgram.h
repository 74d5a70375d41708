#pragma once
/// @file ExpressionProgram.h
/// @brief The compiled form of an Expression (private to the ecosystem layer): a flat list of
/// scalar instructions over registers that each hold a block of values. A vector value lives in
/// three registers (x, y, z), so every instruction is one elementwise loop over a block.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "atoll/ecosystem/Expression.h"

namespace Atoll::ecosystem::detail {

/// @brief Points per block: the length of every register.
inline constexpr std::size_t kBlockSize = 256;

/// @brief The elementwise operations (d = destination; a, b, c = operands in that order).
enum class Op : std::uint8_t {
  Neg,           ///< -a
  Not,           ///< a == 0 ? 1 : 0
  Abs,           ///< |a|
  Sqrt,          ///< sqrt(a)
  Exp,           ///< e^a
  Log,           ///< natural logarithm of a
  Floor,         ///< floor(a)
  Add,           ///< a + b
  Sub,           ///< a - b
  Mul,           ///< a * b
  Div,           ///< a / b
  Min,           ///< b < a ? b : a
  Max,           ///< b > a ? b : a
  Pow,           ///< a^b
  Less,          ///< a < b
  LessEqual,     ///< a <= b
  Greater,       ///< a > b
  GreaterEqual,  ///< a >= b
  Equal,         ///< a == b
  NotEqual,      ///< a != b
  And,           ///< a != 0 and b != 0
  Or,            ///< a != 0 or b != 0
  Step,          ///< b >= a ? 1 : 0 (a = edge, b = x)
  Clamp,         ///< a limited to [b, c]
  Gauss,         ///< exp(-((a - b) / c)^2 / 2)
  Smoothstep,    ///< Hermite step of c from a to b
  Select,        ///< a != 0 ? b : c
  Noise,         ///< value noise of (a / c, b / c) mapped to [0, 1]
  Random,        ///< hash of the position (a, b, c) in [0, 1)
};

/// @brief How many operands an operation reads.
int operandCount(Op op);

/// @brief One instruction: out[dst][i] = op(in[a][i], in[b][i], in[c][i]) for i < n.
struct Instruction {
  Op op = Op::Add;
  std::uint16_t dst = 0;
  std::uint16_t a = 0;
  std::uint16_t b = 0;
  std::uint16_t c = 0;
};

/// @brief Runs one instruction over n <= kBlockSize points. `in` and `out` are indexed by register.
/// Destination and operands never share a register.
void runInstruction(const Instruction& instruction, const double* const* in, double* const* out, std::size_t n,
                    std::uint64_t seed);

/// @brief A register holding a variable (component = -1 for a scalar, 0..2 for x, y, z of a vector).
struct InputRegister {
  std::size_t variable = 0;
  int component = -1;
  std::uint16_t reg = 0;
};

/// @brief A register holding a constant.
struct ConstantRegister {
  std::uint16_t reg = 0;
  double value = 0.0;
};

/// @brief Everything an evaluation needs.
struct ProgramData {
  std::string text;
  std::string field;
  std::uint64_t seed = 0;
  ValueKind kind = ValueKind::Scalar;
  std::vector<ValueKind> variableKinds;  ///< of every compile() variable
  std::vector<std::string> variableNames;
  std::vector<std::size_t> usedVariables;  ///< sorted
  std::vector<Instruction> code;
  std::vector<InputRegister> inputs;
  std::vector<ConstantRegister> constants;
  std::size_t registerCount = 0;
  std::array<std::uint16_t, 3> result{};  ///< [0] for a scalar; x, y, z for a vector
};

/// @brief Parses, type-checks, folds constants and allocates registers.
/// @throws ExpressionError as Expression::compile documents.
ProgramData compileProgram(std::string_view text, const std::vector<VariableInfo>& variables, const std::string& field,
                           std::uint64_t seed, ValueKind resultKind);

}  // namespace Atoll::ecosystem::detail
