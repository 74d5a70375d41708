/// @file ExpressionParser.cpp
/// @brief From the text of an expression to its program: lexer, precedence-climbing parser to a
/// typed syntax tree (kinds checked as the tree is built), then code generation with constant
/// folding and register reuse.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <map>
#include <memory>
#include <optional>

#include "ExpressionProgram.h"

namespace Atoll::ecosystem::detail {

namespace {

// ---------------------------------------------------------------------------------------------
// Names and suggestions

/// @brief Edit distance counting a swap of two neighbouring letters as one edit.
std::size_t editDistance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

/// @brief " (did you mean 'x'?)" for the closest name, or a list of the known names.
std::string suggestion(std::string_view name, const std::vector<std::string>& known) {
  if (known.empty()) return " (none are defined)";
  std::size_t best = std::string::npos;
  std::string closest;
  for (const auto& k : known) {
    const std::size_t d = editDistance(name, k);
    if (d < best) best = d, closest = k;
  }
  if (best <= std::max<std::size_t>(1, (name.size() + 2) / 3)) return " (did you mean '" + closest + "'?)";
  std::string list;
  for (std::size_t i = 0; i < known.size() && i < 12; ++i) list += (i ? ", " : "") + known[i];
  if (known.size() > 12) list += ", ...";
  return " (known: " + list + ")";
}

const char* kindName(ValueKind k) { return k == ValueKind::Scalar ? "scalar" : "vector"; }

// ---------------------------------------------------------------------------------------------
// Functions

enum class Function {
  Min,
  Max,
  Clamp,
  Abs,
  Pow,
  Sqrt,
  Exp,
  Log,
  Floor,
  Gauss,
  Smoothstep,
  Step,
  Noise,
  Random,
  Vec,
  Dot,
  Length,
  Normalize
};

struct FunctionInfo {
  const char* name;
  Function function;
  int minArguments;
  int maxArguments;
  std::array<ValueKind, 3> argumentKinds;
  ValueKind result;
};

constexpr ValueKind S = ValueKind::Scalar;
constexpr ValueKind V = ValueKind::Vector;

constexpr FunctionInfo kFunctions[] = {
    {"min", Function::Min, 2, 2, {S, S, S}, S},
    {"max", Function::Max, 2, 2, {S, S, S}, S},
    {"clamp", Function::Clamp, 3, 3, {S, S, S}, S},
    {"abs", Function::Abs, 1, 1, {S, S, S}, S},
    {"pow", Function::Pow, 2, 2, {S, S, S}, S},
    {"sqrt", Function::Sqrt, 1, 1, {S, S, S}, S},
    {"exp", Function::Exp, 1, 1, {S, S, S}, S},
    {"log", Function::Log, 1, 1, {S, S, S}, S},
    {"floor", Function::Floor, 1, 1, {S, S, S}, S},
    {"gauss", Function::Gauss, 3, 3, {S, S, S}, S},
    {"smoothstep", Function::Smoothstep, 3, 3, {S, S, S}, S},
    {"step", Function::Step, 2, 2, {S, S, S}, S},
    {"noise", Function::Noise, 1, 2, {V, S, S}, S},
    {"random", Function::Random, 1, 1, {V, S, S}, S},
    {"vec", Function::Vec, 3, 3, {S, S, S}, V},
    {"dot", Function::Dot, 2, 2, {V, V, S}, S},
    {"length", Function::Length, 1, 1, {V, S, S}, S},
    {"normalize", Function::Normalize, 1, 1, {V, S, S}, V},
};

const FunctionInfo* findFunction(std::string_view name) {
  for (const auto& f : kFunctions)
    if (name == f.name) return &f;
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// Lexer

enum class TokenType { Number, Name, Symbol, End };

struct Token {
  TokenType type = TokenType::End;
  std::string_view text;    ///< as written ("and", "&&", "depth", "2.5")
  std::string_view symbol;  ///< the operator it stands for ("&&" for "and"); the text otherwise
  double number = 0.0;
  int column = 1;
};

bool isNameStart(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool isDigit(char c) { return c >= '0' && c <= '9'; }

class Lexer {
 public:
  Lexer(std::string_view text, const std::string& field) : text_(text), field_(field) {}

  std::vector<Token> tokens() {
    std::vector<Token> out;
    std::size_t i = 0;
    while (true) {
      while (i < text_.size() && (text_[i] == ' ' || text_[i] == '\t' || text_[i] == '\n' || text_[i] == '\r')) ++i;
      Token t;
      t.column = static_cast<int>(i) + 1;
      if (i >= text_.size()) {
        out.push_back(t);
        return out;
      }
      const char c = text_[i];
      if (isDigit(c) || (c == '.' && i + 1 < text_.size() && isDigit(text_[i + 1]))) {
        std::size_t j = i;
        while (j < text_.size() && isDigit(text_[j])) ++j;
        if (j < text_.size() && text_[j] == '.') ++j;
        while (j < text_.size() && isDigit(text_[j])) ++j;
        if (j < text_.size() && (text_[j] == 'e' || text_[j] == 'E')) {
          std::size_t k = j + 1;
          if (k < text_.size() && (text_[k] == '+' || text_[k] == '-')) ++k;
          if (k >= text_.size() || !isDigit(text_[k]))
            throw ExpressionError(field_, static_cast<int>(j) + 1, "expected digits after the exponent 'e'");
          while (k < text_.size() && isDigit(text_[k])) ++k;
          j = k;
        }
        t.type = TokenType::Number;
        t.text = t.symbol = text_.substr(i, j - i);
        const auto [end, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), t.number);
        if (ec == std::errc::result_out_of_range)
          throw ExpressionError(field_, t.column, "number '" + std::string(t.text) + "' is out of range");
        if (ec != std::errc() || end != t.text.data() + t.text.size())
          throw ExpressionError(field_, t.column, "malformed number '" + std::string(t.text) + "'");
        i = j;
      } else if (isNameStart(c)) {
        std::size_t j = i;
        while (j < text_.size() && (isNameStart(text_[j]) || isDigit(text_[j]))) ++j;
        t.text = t.symbol = text_.substr(i, j - i);
        t.type = TokenType::Name;
        if (t.text == "and") t.type = TokenType::Symbol, t.symbol = "&&";
        if (t.text == "or") t.type = TokenType::Symbol, t.symbol = "||";
        if (t.text == "not") t.type = TokenType::Symbol, t.symbol = "!";
        i = j;
      } else {
        static constexpr std::string_view kTwo[] = {"<=", ">=", "==", "!=", "&&", "||"};
        std::size_t length = 0;
        for (auto s : kTwo)
          if (text_.substr(i, 2) == s) length = 2;
        if (length == 0) {
          if (std::strchr("+-*/<>!?:(),.", c) == nullptr || c == '\0') {
            const std::string shown = (c == '=' || c == '&' || c == '|') ? std::string(2, c) : std::string();
            if (!shown.empty())
              throw ExpressionError(field_, t.column, "unexpected '" + std::string(1, c) + "' (did you mean '" + shown + "'?)");
            const bool printable = static_cast<unsigned char>(c) >= 32 && static_cast<unsigned char>(c) < 127;
            throw ExpressionError(field_, t.column,
                                  printable
                                      ? "unexpected character '" + std::string(1, c) + "'"
                                      : "unexpected character (byte " + std::to_string(static_cast<unsigned char>(c)) + ")");
          }
          length = 1;
        }
        t.type = TokenType::Symbol;
        t.text = t.symbol = text_.substr(i, length);
        i += length;
      }
      out.push_back(t);
    }
  }

 private:
  std::string_view text_;
  const std::string& field_;
};

// ---------------------------------------------------------------------------------------------
// Syntax tree

enum class NodeType { Constant, Variable, Unary, Binary, Ternary, Component, Call };

struct Node {
  NodeType type = NodeType::Constant;
  ValueKind kind = ValueKind::Scalar;
  int column = 1;
  double value = 0.0;                      ///< Constant
  std::size_t variable = 0;                ///< Variable
  std::string_view symbol;                 ///< Unary, Binary: the operator
  int component = 0;                       ///< Component: 0, 1, 2
  const FunctionInfo* function = nullptr;  ///< Call
  std::vector<std::unique_ptr<Node>> children;
};

using NodePtr = std::unique_ptr<Node>;

/// @brief Deepest nesting of parentheses, calls and operators, so that parsing never exhausts the stack.
constexpr int kMaxDepth = 256;

class Parser {
 public:
  Parser(std::vector<Token> tokens, const std::vector<VariableInfo>& variables, const std::string& field)
      : tokens_(std::move(tokens)), variables_(variables), field_(field) {}

  NodePtr parse() {
    if (peek().type == TokenType::End) throw error(peek(), "empty expression");
    NodePtr root = expression();
    if (peek().type != TokenType::End) throw error(peek(), "unexpected '" + std::string(peek().text) + "'");
    return root;
  }

 private:
  const Token& peek() const { return tokens_[position_]; }
  const Token& next() { return tokens_[position_++]; }
  bool isSymbol(std::string_view s) const { return peek().type == TokenType::Symbol && peek().symbol == s; }
  ExpressionError error(const Token& t, const std::string& message) const { return ExpressionError(field_, t.column, message); }
  std::string shown(const Token& t) const { return t.type == TokenType::End ? "the end" : "'" + std::string(t.text) + "'"; }
  void expect(std::string_view s) {
    if (!isSymbol(s)) throw error(peek(), "expected '" + std::string(s) + "', found " + shown(peek()));
    next();
  }

  struct DepthGuard {
    explicit DepthGuard(Parser& p) : parser(p) {
      if (++parser.depth_ > kMaxDepth) throw parser.error(parser.peek(), "the expression is nested too deeply");
    }
    ~DepthGuard() { --parser.depth_; }
    Parser& parser;
  };

  NodePtr expression() {
    DepthGuard guard(*this);
    NodePtr condition = binary(1);
    if (!isSymbol("?")) return condition;
    const Token& question = next();
    NodePtr whenTrue = expression();
    if (!isSymbol(":")) throw error(peek(), "expected ':' of '?', found " + shown(peek()));
    const Token& colon = next();
    NodePtr whenFalse = expression();
    if (condition->kind != ValueKind::Scalar) throw error(question, "the condition of '?' must be a scalar, got a vector");
    if (whenTrue->kind != whenFalse->kind)
      throw error(colon, std::string("the two branches of '?' must have the same kind, got ") + kindName(whenTrue->kind) +
                             " and " + kindName(whenFalse->kind));
    auto node = std::make_unique<Node>();
    node->type = NodeType::Ternary;
    node->kind = whenTrue->kind;
    node->column = question.column;
    node->children.push_back(std::move(condition));
    node->children.push_back(std::move(whenTrue));
    node->children.push_back(std::move(whenFalse));
    return node;
  }

  /// @brief Binding strength of a binary operator, 0 if the token is none.
  static int precedence(const Token& t) {
    if (t.type != TokenType::Symbol) return 0;
    const std::string_view s = t.symbol;
    if (s == "||") return 1;
    if (s == "&&") return 2;
    if (s == "==" || s == "!=") return 3;
    if (s == "<" || s == "<=" || s == ">" || s == ">=") return 4;
    if (s == "+" || s == "-") return 5;
    if (s == "*" || s == "/") return 6;
    return 0;
  }

  NodePtr binary(int minPrecedence) {
    NodePtr left = unary();
    int previous = 0;
    while (true) {
      const int p = precedence(peek());
      if (p == 0 || p < minPrecedence) return left;
      const Token& op = next();
      if ((p == 3 || p == 4) && previous == p) throw error(op, "comparisons do not chain; write 'a < b and b < c'");
      NodePtr right = binary(p + 1);
      left = makeBinary(op, std::move(left), std::move(right));
      previous = p;
    }
  }

  NodePtr makeBinary(const Token& op, NodePtr left, NodePtr right) {
    const std::string_view s = op.symbol;
    const ValueKind a = left->kind, b = right->kind;
    const std::string got = std::string(", got ") + kindName(a) + " and " + kindName(b);
    std::string name = "'";
    name.append(op.text).append("'");
    ValueKind result = ValueKind::Scalar;
    if (s == "+" || s == "-") {
      if (a != b) throw error(op, name + " needs two scalars or two vectors" + got);
      result = a;
    } else if (s == "*") {
      if (a == ValueKind::Vector && b == ValueKind::Vector)
        throw error(op, name + " needs two scalars or a vector and a scalar" + got + " (use dot(u, v))");
      result = (a == ValueKind::Vector || b == ValueKind::Vector) ? ValueKind::Vector : ValueKind::Scalar;
    } else if (s == "/") {
      if (b == ValueKind::Vector) throw error(op, name + " needs two scalars or a vector divided by a scalar" + got);
      result = a;
    } else {
      if (a != ValueKind::Scalar || b != ValueKind::Scalar) throw error(op, name + " needs two scalars" + got);
    }
    auto node = std::make_unique<Node>();
    node->type = NodeType::Binary;
    node->kind = result;
    node->column = op.column;
    node->symbol = s;
    node->children.push_back(std::move(left));
    node->children.push_back(std::move(right));
    return node;
  }

  NodePtr unary() {
    DepthGuard guard(*this);
    if (isSymbol("-") || isSymbol("!")) {
      const Token& op = next();
      NodePtr operand = unary();
      if (op.symbol == "!" && operand->kind != ValueKind::Scalar)
        throw error(op, "'" + std::string(op.text) + "' needs a scalar, got a vector");
      auto node = std::make_unique<Node>();
      node->type = NodeType::Unary;
      node->kind = operand->kind;
      node->column = op.column;
      node->symbol = op.symbol;
      node->children.push_back(std::move(operand));
      return node;
    }
    return postfix();
  }

  NodePtr postfix() {
    NodePtr node = primary();
    while (isSymbol(".")) {
      const Token& dot = next();
      const Token& name = peek();
      if (name.type != TokenType::Name) throw error(name, "expected x, y or z after '.', found " + shown(name));
      next();
      int component = -1;
      if (name.text == "x") component = 0;
      if (name.text == "y") component = 1;
      if (name.text == "z") component = 2;
      if (component < 0) throw error(name, "unknown component '" + std::string(name.text) + "' (use x, y or z)");
      if (node->kind != ValueKind::Vector) throw error(dot, "'." + std::string(name.text) + "' needs a vector, got a scalar");
      auto access = std::make_unique<Node>();
      access->type = NodeType::Component;
      access->kind = ValueKind::Scalar;
      access->column = dot.column;
      access->component = component;
      access->children.push_back(std::move(node));
      node = std::move(access);
    }
    return node;
  }

  NodePtr primary() {
    const Token& t = peek();
    if (t.type == TokenType::Number) {
      next();
      auto node = std::make_unique<Node>();
      node->type = NodeType::Constant;
      node->column = t.column;
      node->value = t.number;
      return node;
    }
    if (t.type == TokenType::Name) {
      next();
      if (isSymbol("(")) return call(t);
      for (std::size_t v = 0; v < variables_.size(); ++v) {
        if (variables_[v].name == t.text) {
          auto node = std::make_unique<Node>();
          node->type = NodeType::Variable;
          node->kind = variables_[v].kind;
          node->column = t.column;
          node->variable = v;
          return node;
        }
      }
      if (findFunction(t.text))
        throw error(t, "'" + std::string(t.text) + "' is a function; call it as " + std::string(t.text) + "(...)");
      std::vector<std::string> names;
      for (const auto& v : variables_) names.push_back(v.name);
      throw error(t, "unknown variable '" + std::string(t.text) + "'" + suggestion(t.text, names));
    }
    if (isSymbol("(")) {
      next();
      NodePtr inner = expression();
      expect(")");
      return inner;
    }
    if (t.type == TokenType::End) throw error(t, "expected a value, found the end");
    throw error(t, "expected a value, found '" + std::string(t.text) + "'");
  }

  NodePtr call(const Token& name) {
    const FunctionInfo* f = findFunction(name.text);
    if (!f) {
      std::vector<std::string> names;
      for (const auto& k : kFunctions) names.push_back(k.name);
      throw error(name, "unknown function '" + std::string(name.text) + "'" + suggestion(name.text, names));
    }
    expect("(");
    auto node = std::make_unique<Node>();
    node->type = NodeType::Call;
    node->kind = f->result;
    node->column = name.column;
    node->function = f;
    std::vector<int> columns;
    if (!isSymbol(")")) {
      while (true) {
        columns.push_back(peek().column);
        node->children.push_back(expression());
        if (!isSymbol(",")) break;
        next();
      }
    }
    if (!isSymbol(")")) throw error(peek(), "expected ',' or ')', found " + shown(peek()));
    next();
    const int count = static_cast<int>(node->children.size());
    if (count < f->minArguments || count > f->maxArguments) {
      const std::string wanted = f->minArguments == f->maxArguments
                                     ? std::to_string(f->minArguments)
                                     : std::to_string(f->minArguments) + " or " + std::to_string(f->maxArguments);
      const bool one = f->minArguments == 1 && f->maxArguments == 1;
      throw error(name, std::string(f->name) + " takes " + wanted + (one ? " argument" : " arguments") + ", got " +
                            std::to_string(count));
    }
    for (int i = 0; i < count; ++i) {
      if (node->children[i]->kind != f->argumentKinds[i])
        throw ExpressionError(field_, columns[i],
                              std::string(f->name) + " needs a " + kindName(f->argumentKinds[i]) + " as argument " +
                                  std::to_string(i + 1) + ", got a " + kindName(node->children[i]->kind));
    }
    return node;
  }

  std::vector<Token> tokens_;
  std::size_t position_ = 0;
  int depth_ = 0;
  const std::vector<VariableInfo>& variables_;
  const std::string& field_;
};

// ---------------------------------------------------------------------------------------------
// Code generation

/// @brief A value in registers: [0] for a scalar, x y z for a vector.
struct Value {
  ValueKind kind = ValueKind::Scalar;
  std::array<std::uint16_t, 3> reg{};
};

class CodeGenerator {
 public:
  CodeGenerator(ProgramData& program, const std::string& field) : p_(program), field_(field) {}

  /// @brief The registers of a node's value; a scalar's register repeats in reg[1] and reg[2], so
  /// that it can stand as the operand of every component of a vector operation.
  Value generate(const Node& n) {
    Value v = generateNode(n);
    if (v.kind == ValueKind::Scalar) v.reg[1] = v.reg[2] = v.reg[0];
    return v;
  }

  void finish(const Value& result) {
    p_.result = result.reg;
    pruneDeadCode();
    std::sort(p_.usedVariables.begin(), p_.usedVariables.end());
    p_.usedVariables.erase(std::unique(p_.usedVariables.begin(), p_.usedVariables.end()), p_.usedVariables.end());
  }

 private:
  Value generateNode(const Node& n) {
    switch (n.type) {
      case NodeType::Constant:
        return scalar(constant(n.value));
      case NodeType::Variable: {
        Value v{n.kind, {}};
        const int components = n.kind == ValueKind::Vector ? 3 : 1;
        for (int c = 0; c < components; ++c) v.reg[c] = input(n.variable, n.kind == ValueKind::Vector ? c : -1);
        return v;
      }
      case NodeType::Component: {
        const Node& inner = *n.children[0];
        if (inner.type == NodeType::Variable) return scalar(input(inner.variable, n.component));
        const Value v = generate(inner);
        for (int c = 0; c < 3; ++c)
          if (c != n.component) release(v.reg[c]);
        return scalar(v.reg[n.component]);
      }
      case NodeType::Unary: {
        const Value a = generate(*n.children[0]);
        const Op op = n.symbol == "-" ? Op::Neg : Op::Not;
        Value r{a.kind, {}};
        for (int c = 0; c < components(a); ++c) r.reg[c] = emit(op, a.reg[c]);
        release(a);
        return r;
      }
      case NodeType::Binary:
        return binary(n);
      case NodeType::Ternary: {
        const Value k = generate(*n.children[0]);
        const Value a = generate(*n.children[1]);
        const Value b = generate(*n.children[2]);
        Value r{a.kind, {}};
        for (int c = 0; c < components(a); ++c) r.reg[c] = emit(Op::Select, k.reg[0], a.reg[c], b.reg[c]);
        release(k), release(a), release(b);
        return r;
      }
      case NodeType::Call:
        return call(n);
    }
    return {};
  }

  enum class Role { Temporary, Constant, Input };

  static int components(const Value& v) { return v.kind == ValueKind::Vector ? 3 : 1; }
  static Value scalar(std::uint16_t reg) { return Value{ValueKind::Scalar, {reg, reg, reg}}; }

  std::uint16_t newRegister(Role role) {
    if (roles_.size() >= 65535) throw ExpressionError(field_, 1, "the expression is too long");
    roles_.push_back(role);
    values_.push_back(0.0);
    free_.push_back(false);
    p_.registerCount = roles_.size();
    return static_cast<std::uint16_t>(roles_.size() - 1);
  }

  std::uint16_t constant(double value) {
    std::uint64_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    const auto found = constants_.find(bits);
    if (found != constants_.end()) return found->second;
    const std::uint16_t r = newRegister(Role::Constant);
    values_[r] = value;
    constants_.emplace(bits, r);
    p_.constants.push_back({r, value});
    return r;
  }

  std::uint16_t input(std::size_t variable, int component) {
    const auto key = std::make_pair(variable, component);
    const auto found = inputs_.find(key);
    if (found != inputs_.end()) return found->second;
    const std::uint16_t r = newRegister(Role::Input);
    inputs_.emplace(key, r);
    p_.inputs.push_back({variable, component, r});
    p_.usedVariables.push_back(variable);
    return r;
  }

  std::uint16_t temporary() {
    if (!freeList_.empty()) {
      const std::uint16_t r = freeList_.back();
      freeList_.pop_back();
      free_[r] = false;
      return r;
    }
    return newRegister(Role::Temporary);
  }

  void release(std::uint16_t r) {
    if (roles_[r] != Role::Temporary || free_[r]) return;
    free_[r] = true;
    freeList_.push_back(r);
  }
  void release(const Value& v) {
    for (int c = 0; c < components(v); ++c) release(v.reg[c]);
  }

  /// @brief One instruction, or its value when every operand is a constant.
  std::uint16_t emit(Op op, std::uint16_t a, std::uint16_t b = 0, std::uint16_t c = 0) {
    const std::uint16_t operands[3] = {a, b, c};
    const int count = operandCount(op);
    bool allConstant = true;
    for (int i = 0; i < count; ++i) allConstant = allConstant && roles_[operands[i]] == Role::Constant;
    if (allConstant) {
      double in[3] = {values_[a], count > 1 ? values_[b] : 0.0, count > 2 ? values_[c] : 0.0};
      double result = 0.0;
      const double* inputs[4] = {&in[0], &in[1], &in[2], &result};
      double* outputs[4] = {nullptr, nullptr, nullptr, &result};
      runInstruction(Instruction{op, 3, 0, 1, 2}, inputs, outputs, 1, p_.seed);
      return constant(result);
    }
    const std::uint16_t d = temporary();
    p_.code.push_back(Instruction{op, d, a, count > 1 ? b : a, count > 2 ? c : a});
    return d;
  }

  Value binary(const Node& n) {
    const Value a = generate(*n.children[0]);
    const Value b = generate(*n.children[1]);
    const std::string_view s = n.symbol;
    Op op = Op::Add;
    if (s == "+") op = Op::Add;
    if (s == "-") op = Op::Sub;
    if (s == "*") op = Op::Mul;
    if (s == "/") op = Op::Div;
    if (s == "<") op = Op::Less;
    if (s == "<=") op = Op::LessEqual;
    if (s == ">") op = Op::Greater;
    if (s == ">=") op = Op::GreaterEqual;
    if (s == "==") op = Op::Equal;
    if (s == "!=") op = Op::NotEqual;
    if (s == "&&") op = Op::And;
    if (s == "||") op = Op::Or;
    Value r{n.kind, {}};
    // A scalar operand of a vector operation is read by all three components (reg[c] repeats it).
    for (int c = 0; c < components(r); ++c) r.reg[c] = emit(op, a.reg[c], b.reg[c]);
    release(a), release(b);
    return r;
  }

  Value call(const Node& n) {
    std::vector<Value> args;
    for (const auto& child : n.children) args.push_back(generate(*child));
    auto arg = [&](int i) { return args[static_cast<std::size_t>(i)].reg[0]; };
    Value r{n.kind, {}};
    switch (n.function->function) {
      case Function::Min:
        r = scalar(emit(Op::Min, arg(0), arg(1)));
        break;
      case Function::Max:
        r = scalar(emit(Op::Max, arg(0), arg(1)));
        break;
      case Function::Clamp:
        r = scalar(emit(Op::Clamp, arg(0), arg(1), arg(2)));
        break;
      case Function::Abs:
        r = scalar(emit(Op::Abs, arg(0)));
        break;
      case Function::Pow:
        r = scalar(emit(Op::Pow, arg(0), arg(1)));
        break;
      case Function::Sqrt:
        r = scalar(emit(Op::Sqrt, arg(0)));
        break;
      case Function::Exp:
        r = scalar(emit(Op::Exp, arg(0)));
        break;
      case Function::Log:
        r = scalar(emit(Op::Log, arg(0)));
        break;
      case Function::Floor:
        r = scalar(emit(Op::Floor, arg(0)));
        break;
      case Function::Gauss:
        r = scalar(emit(Op::Gauss, arg(0), arg(1), arg(2)));
        break;
      case Function::Smoothstep:
        r = scalar(emit(Op::Smoothstep, arg(0), arg(1), arg(2)));
        break;
      case Function::Step:
        r = scalar(emit(Op::Step, arg(0), arg(1)));
        break;
      case Function::Noise: {
        const std::uint16_t scale = args.size() > 1 ? arg(1) : constant(1.0);
        r = scalar(emit(Op::Noise, args[0].reg[0], args[0].reg[1], scale));
        break;
      }
      case Function::Random:
        r = scalar(emit(Op::Random, args[0].reg[0], args[0].reg[1], args[0].reg[2]));
        break;
      case Function::Vec:
        // The components are copied so that releasing the vector frees each register once.
        r = Value{ValueKind::Vector, {arg(0), arg(1), arg(2)}};
        return r;
      case Function::Dot:
        r = scalar(dot(args[0], args[1]));
        break;
      case Function::Length: {
        const std::uint16_t squared = dot(args[0], args[0]);
        r = scalar(emit(Op::Sqrt, squared));
        release(squared);
        break;
      }
      case Function::Normalize: {
        const std::uint16_t squared = dot(args[0], args[0]);
        const std::uint16_t length = emit(Op::Sqrt, squared);
        release(squared);
        r = Value{ValueKind::Vector, {}};
        for (int c = 0; c < 3; ++c) r.reg[c] = emit(Op::Div, args[0].reg[c], length);
        release(length);
        break;
      }
    }
    for (const auto& a : args) release(a);
    return r;
  }

  /// @brief u.x * v.x + u.y * v.y + u.z * v.z, in that order.
  std::uint16_t dot(const Value& u, const Value& v) {
    const std::uint16_t xx = emit(Op::Mul, u.reg[0], v.reg[0]);
    const std::uint16_t yy = emit(Op::Mul, u.reg[1], v.reg[1]);
    const std::uint16_t sum = emit(Op::Add, xx, yy);
    release(xx), release(yy);
    const std::uint16_t zz = emit(Op::Mul, u.reg[2], v.reg[2]);
    const std::uint16_t total = emit(Op::Add, sum, zz);
    release(sum), release(zz);
    return total;
  }

  ProgramData& p_;
  const std::string& field_;
  std::vector<Role> roles_;
  std::vector<double> values_;  ///< of constant registers
  std::vector<bool> free_;
  std::vector<std::uint16_t> freeList_;
  std::map<std::uint64_t, std::uint16_t> constants_;
  std::map<std::pair<std::size_t, int>, std::uint16_t> inputs_;

  /// @brief Drops the instructions whose value nothing reads and the inputs no instruction reads
  /// (a vector variable is loaded by component: noise(p, s) reads p.x and p.y, not p.z). One pass
  /// backwards with the registers still to be computed; a register reused for a later value is
  /// live again only once that value is read.
  void pruneDeadCode() {
    std::vector<char> live(p_.registerCount, 0);
    for (std::uint16_t r : p_.result) live[r] = 1;
    std::vector<Instruction> kept;
    for (auto it = p_.code.rbegin(); it != p_.code.rend(); ++it) {
      if (!live[it->dst]) continue;
      live[it->dst] = 0;
      const std::uint16_t operands[3] = {it->a, it->b, it->c};
      for (int k = 0; k < operandCount(it->op); ++k) live[operands[k]] = 1;
      kept.push_back(*it);
    }
    p_.code.assign(kept.rbegin(), kept.rend());
    std::erase_if(p_.inputs, [&](const InputRegister& in) { return !live[in.reg]; });
  }
};

}  // namespace

ProgramData compileProgram(std::string_view text, const std::vector<VariableInfo>& variables, const std::string& field,
                           std::uint64_t seed, ValueKind resultKind) {
  ProgramData p;
  p.text = std::string(text);
  p.field = field;
  p.seed = seed;
  for (const auto& v : variables) {
    p.variableKinds.push_back(v.kind);
    p.variableNames.push_back(v.name);
  }
  Parser parser(Lexer(text, field).tokens(), variables, field);
  const NodePtr root = parser.parse();
  if (root->kind != resultKind)
    throw ExpressionError(
        field, 1, std::string("the expression gives a ") + kindName(root->kind) + ", a " + kindName(resultKind) + " is expected");
  p.kind = root->kind;
  CodeGenerator generator(p, field);
  generator.finish(generator.generate(*root));
  return p;
}

}  // namespace Atoll::ecosystem::detail
