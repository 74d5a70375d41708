// The expression language of fitness and skeleton-fitting functions (thesis §3.4): every operator
// and function against hand-written references, precedence, errors with columns, bindings,
// block boundaries and determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "atoll/core/Noise.h"
#include "atoll/ecosystem/Expression.h"

using Atoll::Vec3;
using namespace Atoll::ecosystem;

namespace {

const std::vector<VariableInfo> kVariables = {{"a", ValueKind::Scalar},
                                              {"b", ValueKind::Scalar},
                                              {"c", ValueKind::Scalar},
                                              {"u", ValueKind::Vector},
                                              {"v", ValueKind::Vector}};

/// Random inputs: a, b in [-3, 3], c in [0.5, 4] (positive), u, v vectors in [-3, 3]^3.
struct Inputs {
  std::vector<double> a, b, c;
  std::vector<Vec3> u, v;
  explicit Inputs(std::size_t n, unsigned seed = 7) {
    std::mt19937_64 g(seed);
    std::uniform_real_distribution<double> any(-3.0, 3.0), positive(0.5, 4.0);
    for (std::size_t i = 0; i < n; ++i) {
      a.push_back(any(g));
      b.push_back(any(g));
      c.push_back(positive(g));
      u.emplace_back(any(g), any(g), any(g));
      v.emplace_back(any(g), any(g), any(g));
    }
  }
  Bindings bind() const {
    Bindings bindings(5);
    bindings.scalars(0, a.data());
    bindings.scalars(1, b.data());
    bindings.scalars(2, c.data());
    bindings.vectors(3, u.data());
    bindings.vectors(4, v.data());
    return bindings;
  }
};

std::vector<double> run(const std::string& text, const Inputs& in, std::uint64_t seed = 0) {
  const Expression e = Expression::compile(text, kVariables, "test", seed);
  std::vector<double> out(in.a.size());
  e.evaluate(in.bind(), out.size(), out.data());
  return out;
}

std::vector<Vec3> runVector(const std::string& text, const Inputs& in) {
  const Expression e = Expression::compile(text, kVariables, "test", 0, ValueKind::Vector);
  std::vector<Vec3> out(in.a.size());
  e.evaluate(in.bind(), out.size(), out.data());
  return out;
}

void expectNear(double got, double want, const std::string& what) {
  if (std::isnan(want)) {
    EXPECT_TRUE(std::isnan(got)) << what;
  } else if (std::isinf(want)) {
    EXPECT_EQ(got, want) << what;
  } else {
    EXPECT_NEAR(got, want, 1e-12 * std::max(1.0, std::fabs(want))) << what;
  }
}

using ScalarReference = std::function<double(double, double, double, Vec3, Vec3)>;
using VectorReference = std::function<Vec3(double, double, double, Vec3, Vec3)>;

double noise01(double x, double y, double scale, std::uint64_t seed) {
  return 0.5 * Atoll::valueNoise(x / scale, y / scale, seed) + 0.5;
}

std::string message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// Compiles `text` expecting an ExpressionError at `column` whose message contains `part`.
void expectError(const std::string& text, int column, const std::string& part, ValueKind resultKind = ValueKind::Scalar) {
  try {
    Expression::compile(text, kVariables, "types.coral.fitness", 0, resultKind);
    ADD_FAILURE() << "no error for: " << text;
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.column(), column) << text << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << text << ": " << e.what();
    EXPECT_EQ(e.field(), "types.coral.fitness");
  }
}

}  // namespace

TEST(Expression, ScalarOperatorsAndFunctionsMatchReferences) {
  const Inputs in(300);
  const std::vector<std::pair<std::string, ScalarReference>> cases = {
      {"a + b", [](double a, double b, double, Vec3, Vec3) { return a + b; }},
      {"a - b", [](double a, double b, double, Vec3, Vec3) { return a - b; }},
      {"a * b", [](double a, double b, double, Vec3, Vec3) { return a * b; }},
      {"a / c", [](double a, double, double c, Vec3, Vec3) { return a / c; }},
      {"-a", [](double a, double, double, Vec3, Vec3) { return -a; }},
      {"a < b", [](double a, double b, double, Vec3, Vec3) { return a < b ? 1.0 : 0.0; }},
      {"a <= b", [](double a, double b, double, Vec3, Vec3) { return a <= b ? 1.0 : 0.0; }},
      {"a > b", [](double a, double b, double, Vec3, Vec3) { return a > b ? 1.0 : 0.0; }},
      {"a >= b", [](double a, double b, double, Vec3, Vec3) { return a >= b ? 1.0 : 0.0; }},
      {"floor(a) == floor(b)", [](double a, double b, double, Vec3, Vec3) { return std::floor(a) == std::floor(b); }},
      {"floor(a) != floor(b)", [](double a, double b, double, Vec3, Vec3) { return std::floor(a) != std::floor(b); }},
      {"a > 0 and b > 0", [](double a, double b, double, Vec3, Vec3) { return a > 0 && b > 0 ? 1.0 : 0.0; }},
      {"a > 0 && b > 0", [](double a, double b, double, Vec3, Vec3) { return a > 0 && b > 0 ? 1.0 : 0.0; }},
      {"a > 0 or b > 0", [](double a, double b, double, Vec3, Vec3) { return a > 0 || b > 0 ? 1.0 : 0.0; }},
      {"a > 0 || b > 0", [](double a, double b, double, Vec3, Vec3) { return a > 0 || b > 0 ? 1.0 : 0.0; }},
      {"not (a > 0)", [](double a, double, double, Vec3, Vec3) { return a > 0 ? 0.0 : 1.0; }},
      {"!(a > 0)", [](double a, double, double, Vec3, Vec3) { return a > 0 ? 0.0 : 1.0; }},
      {"a > b ? a : b * 2", [](double a, double b, double, Vec3, Vec3) { return a > b ? a : b * 2; }},
      {"min(a, b)", [](double a, double b, double, Vec3, Vec3) { return std::min(a, b); }},
      {"max(a, b)", [](double a, double b, double, Vec3, Vec3) { return std::max(a, b); }},
      {"clamp(a, -1, 0.5)", [](double a, double, double, Vec3, Vec3) { return std::clamp(a, -1.0, 0.5); }},
      {"abs(a)", [](double a, double, double, Vec3, Vec3) { return std::fabs(a); }},
      {"pow(c, a)", [](double a, double, double c, Vec3, Vec3) { return std::pow(c, a); }},
      {"sqrt(c)", [](double, double, double c, Vec3, Vec3) { return std::sqrt(c); }},
      {"exp(a)", [](double a, double, double, Vec3, Vec3) { return std::exp(a); }},
      {"log(c)", [](double, double, double c, Vec3, Vec3) { return std::log(c); }},
      {"floor(a)", [](double a, double, double, Vec3, Vec3) { return std::floor(a); }},
      {"gauss(a, b, c)",
       [](double a, double b, double c, Vec3, Vec3) { return std::exp(-((a - b) / c) * ((a - b) / c) / 2.0); }},
      {"smoothstep(-1, 2, a)",
       [](double a, double, double, Vec3, Vec3) {
         if (a <= -1) return 0.0;
         if (a >= 2) return 1.0;
         const double t = (a + 1) / 3;
         return 3 * t * t - 2 * t * t * t;
       }},
      {"step(b, a)", [](double a, double b, double, Vec3, Vec3) { return a >= b ? 1.0 : 0.0; }},
      {"u.x", [](double, double, double, Vec3 u, Vec3) { return u.x; }},
      {"u.y", [](double, double, double, Vec3 u, Vec3) { return u.y; }},
      {"(u + v).z", [](double, double, double, Vec3 u, Vec3 v) { return u.z + v.z; }},
      {"dot(u, v)", [](double, double, double, Vec3 u, Vec3 v) { return u.x * v.x + u.y * v.y + u.z * v.z; }},
      {"length(u)", [](double, double, double, Vec3 u, Vec3) { return std::sqrt(u.x * u.x + u.y * u.y + u.z * u.z); }},
      {"length(normalize(u))", [](double, double, double, Vec3, Vec3) { return 1.0; }},
      {"vec(a, b, c).y", [](double, double b, double, Vec3, Vec3) { return b; }},
      {"noise(u)", [](double, double, double, Vec3 u, Vec3) { return noise01(u.x, u.y, 1.0, 0); }},
      {"noise(u, c)", [](double, double, double c, Vec3 u, Vec3) { return noise01(u.x, u.y, c, 0); }},
      {"a * 2 + b / 4 - c", [](double a, double b, double c, Vec3, Vec3) { return a * 2 + b / 4 - c; }},
  };
  for (const auto& [text, reference] : cases) {
    const std::vector<double> out = run(text, in);
    for (std::size_t i = 0; i < out.size(); ++i) expectNear(out[i], reference(in.a[i], in.b[i], in.c[i], in.u[i], in.v[i]), text);
  }
}

TEST(Expression, VectorOperatorsMatchReferences) {
  const Inputs in(300);
  const std::vector<std::pair<std::string, VectorReference>> cases = {
      {"u + v", [](double, double, double, Vec3 u, Vec3 v) { return u + v; }},
      {"u - v", [](double, double, double, Vec3 u, Vec3 v) { return u - v; }},
      {"u * a", [](double a, double, double, Vec3 u, Vec3) { return u * a; }},
      {"a * u", [](double a, double, double, Vec3 u, Vec3) { return a * u; }},
      {"u / c", [](double, double, double c, Vec3 u, Vec3) { return u / c; }},
      {"-u", [](double, double, double, Vec3 u, Vec3) { return -u; }},
      {"vec(a, b, c)", [](double a, double b, double c, Vec3, Vec3) { return Vec3(a, b, c); }},
      {"normalize(u)", [](double, double, double, Vec3 u, Vec3) { return u / std::sqrt(glm::dot(u, u)); }},
      {"a > 0 ? u : v", [](double a, double, double, Vec3 u, Vec3 v) { return a > 0 ? u : v; }},
      {"vec(u.y, v.x, 1) * 2", [](double, double, double, Vec3 u, Vec3 v) { return Vec3(u.y, v.x, 1) * 2.0; }},
  };
  for (const auto& [text, reference] : cases) {
    const std::vector<Vec3> out = runVector(text, in);
    for (std::size_t i = 0; i < out.size(); ++i) {
      const Vec3 want = reference(in.a[i], in.b[i], in.c[i], in.u[i], in.v[i]);
      for (int k = 0; k < 3; ++k) expectNear(out[i][k], want[k], text);
    }
  }
}

TEST(Expression, NoiseIsValueNoiseOnAGrid) {
  // Neighbouring grid points share lattice cells, as in a fitness map.
  const std::size_t n = 4000;
  std::vector<Vec3> p(n);
  for (std::size_t k = 0; k < n; ++k)
    p[k] = Vec3(-20.0 + 0.37 * static_cast<double>(k % 100), 0.29 * static_cast<double>(k / 100), 0);
  Bindings bindings(5);
  bindings.vectors(3, p.data());
  bindings.constant(2, 3.5);
  const Expression e = Expression::compile("noise(u, c)", kVariables, "f", 11);
  std::vector<double> out(n);
  e.evaluate(bindings, n, out.data());
  for (std::size_t k = 0; k < n; ++k) expectNear(out[k], noise01(p[k].x, p[k].y, 3.5, 11), "grid noise");
  bindings.constant(3, Vec3(NAN, 1.0, 0.0));
  e.evaluate(bindings, 1, out.data());
  EXPECT_TRUE(std::isnan(out[0]));
}

// noise over arrays where far, infinite and NaN points sit among ordinary ones in the same block
// (the block is cut into runs of points in one cell): each point gets valueNoise's value.
TEST(Expression, NoiseOfFarAndNaNPointsAmongOthersInOneBlock) {
  const std::size_t n = 700;
  std::vector<Vec3> p(n);
  for (std::size_t k = 0; k < n; ++k) {
    p[k] = Vec3(0.11 * static_cast<double>(k), -3.0 + 0.05 * static_cast<double>(k % 40), 0.0);
    if (k % 37 == 5) p[k].x = 1e25;
    if (k % 53 == 9) p[k].y = -INFINITY;
    if (k % 61 == 13) p[k].x = NAN;
  }
  Bindings bindings(5);
  bindings.vectors(3, p.data());
  bindings.constant(2, 0.8);
  const Expression e = Expression::compile("noise(u, c)", kVariables, "f", 3);
  std::vector<double> out(n);
  e.evaluate(bindings, n, out.data());
  for (std::size_t k = 0; k < n; ++k) expectNear(out[k], noise01(p[k].x, p[k].y, 0.8, 3), "point " + std::to_string(k));
}

// exp() is evaluated without branches so that its loop vectorises: within 2 units in the last
// place of std::exp over the whole range, the subnormal results included, and the same limits.
TEST(Expression, ExpIsWithinTwoUlpOfTheLibraryOverItsWholeRange) {
  std::mt19937_64 g(23);
  std::uniform_real_distribution<double> wide(-760.0, 720.0), narrow(-2.0, 2.0), low(-745.2, -708.0);
  std::vector<double> x;
  for (int k = 0; k < 40000; ++k) x.push_back(k % 3 == 0 ? wide(g) : k % 3 == 1 ? narrow(g) : low(g));
  for (double v : {0.0, -0.0, 1.0, -1.0, 709.78, 709.79, -745.13, -745.14, 1e-300, -1e-300, 1e300, -1e300}) x.push_back(v);
  const std::size_t n = x.size();
  Bindings bindings(5);
  bindings.scalars(0, x.data());
  std::vector<double> out(n);
  Expression::compile("exp(a)", kVariables, "f").evaluate(bindings, n, out.data());
  double worst = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double want = std::exp(x[k]);
    if (want == 0.0 || std::isinf(want)) {
      ASSERT_EQ(out[k], want) << x[k];
      continue;
    }
    const double ulp = std::nextafter(want, INFINITY) - want;
    worst = std::max(worst, std::abs(out[k] - want) / ulp);
    ASSERT_LE(std::abs(out[k] - want), 2.0 * ulp) << "exp(" << x[k] << ")";
  }
  EXPECT_GT(worst, 0.0);  // not the library itself
  const double specials[] = {NAN, INFINITY, -INFINITY};
  bindings.scalars(0, specials);
  double got[3];
  Expression::compile("exp(a)", kVariables, "f").evaluate(bindings, 3, got);
  EXPECT_TRUE(std::isnan(got[0]));
  EXPECT_EQ(got[1], INFINITY);
  EXPECT_EQ(got[2], 0.0);
}

TEST(Expression, GaussAndSmoothstepClosedForms) {
  const Inputs in(1);
  EXPECT_EQ(run("gauss(5, 5, 3)", in)[0], 1.0);
  EXPECT_NEAR(run("gauss(8, 5, 3)", in)[0], std::exp(-0.5), 1e-15);
  EXPECT_NEAR(run("gauss(-1, 5, 3)", in)[0], std::exp(-2.0), 1e-15);
  EXPECT_EQ(run("smoothstep(0.2, 0.6, 0.1)", in)[0], 0.0);
  EXPECT_EQ(run("smoothstep(0.2, 0.6, 0.7)", in)[0], 1.0);
  EXPECT_NEAR(run("smoothstep(0.2, 0.6, 0.4)", in)[0], 0.5, 1e-15);
  EXPECT_NEAR(run("smoothstep(0, 1, 0.25)", in)[0], 0.15625, 1e-15);
}

TEST(Expression, PrecedenceAndAssociativity) {
  const Inputs in(1);
  EXPECT_EQ(run("1 + 2 * 3", in)[0], 7.0);
  EXPECT_EQ(run("(1 + 2) * 3", in)[0], 9.0);
  EXPECT_EQ(run("8 - 3 - 2", in)[0], 3.0);
  EXPECT_EQ(run("8 / 4 / 2", in)[0], 1.0);
  EXPECT_EQ(run("-2 * 3", in)[0], -6.0);
  EXPECT_EQ(run("--2", in)[0], 2.0);
  EXPECT_EQ(run("1 + 2 < 4", in)[0], 1.0);
  EXPECT_EQ(run("1 < 2 == 1", in)[0], 1.0);
  EXPECT_EQ(run("1 or 0 and 0", in)[0], 1.0);       // and binds tighter than or
  EXPECT_EQ(run("0 ? 1 : 0 ? 2 : 3", in)[0], 3.0);  // right-associative
  EXPECT_EQ(run("1 ? 2 : 3 + 10", in)[0], 2.0);
  EXPECT_EQ(run("2.5e1 + .5", in)[0], 25.5);
  EXPECT_EQ(run("not 0 + 1", in)[0], 2.0);  // not binds like unary minus
}

TEST(Expression, DivisionAndLogFollowIeee) {
  const Inputs in(1);
  EXPECT_EQ(run("1 / 0", in)[0], INFINITY);
  EXPECT_EQ(run("-1 / 0", in)[0], -INFINITY);
  EXPECT_TRUE(std::isnan(run("0 / 0", in)[0]));
  EXPECT_TRUE(std::isnan(run("log(-1)", in)[0]));
  EXPECT_EQ(run("log(0)", in)[0], -INFINITY);
  EXPECT_TRUE(std::isnan(run("sqrt(-1)", in)[0]));
  EXPECT_EQ(run("0 / 0 == 0 / 0", in)[0], 0.0);
  EXPECT_EQ(run("0.1 + 0.2 == 0.3", in)[0], 0.0);  // exact comparison
  EXPECT_EQ(run("0.5 + 0.25 == 0.75", in)[0], 1.0);
}

TEST(Expression, ErrorsNameTheColumn) {
  expectError("", 1, "empty expression");
  expectError("   ", 4, "empty expression");
  expectError("(a + b", 7, "expected ')'");
  expectError("a +", 4, "expected a value");
  expectError("a b", 3, "unexpected 'b'");
  expectError("a # b", 3, "unexpected character '#'");
  expectError("a = b", 3, "did you mean '=='");
  expectError("dpeth * 2", 1, "unknown variable 'dpeth'");
  expectError("a + gaus(a, 1, 2)", 5, "unknown function 'gaus' (did you mean 'gauss'?)");
  expectError("smoothstep(0.2, a)", 1, "smoothstep takes 3 arguments, got 2");
  expectError("abs(a, b)", 1, "abs takes 1 argument, got 2");
  expectError("noise(u, 1, 2)", 1, "noise takes 1 or 2 arguments, got 3");
  expectError("a + u", 3, "'+' needs two scalars or two vectors, got scalar and vector");
  expectError("u * v", 3, "'*' needs two scalars or a vector and a scalar, got vector and vector");
  expectError("a / u", 3, "'/' needs two scalars or a vector divided by a scalar");
  expectError("u < v", 3, "'<' needs two scalars, got vector and vector");
  expectError("a == u", 3, "'==' needs two scalars, got scalar and vector");
  expectError("u and a", 3, "'and' needs two scalars");
  expectError("!u", 1, "'!' needs a scalar");
  expectError("a.x", 2, "'.x' needs a vector");
  expectError("u.w", 3, "unknown component 'w'");
  expectError("u ? a : b", 3, "condition of '?' must be a scalar");
  expectError("a ? a : u", 7, "same kind, got scalar and vector");
  expectError("a ? b", 6, "expected ':'");
  expectError("gauss(u, 1, 2)", 7, "gauss needs a scalar as argument 1, got a vector");
  expectError("noise(a)", 7, "noise needs a vector as argument 1");
  expectError("u + v", 1, "gives a vector, a scalar is expected");
  expectError("a", 1, "gives a scalar, a vector is expected", ValueKind::Vector);
  expectError("a < b < c", 7, "comparisons do not chain");
  expectError("gauss + 1", 1, "'gauss' is a function");
  expectError("1e", 2, "exponent");
  expectError(std::string(300, '(') + "1" + std::string(300, ')'), 129, "nested too deeply");
}

TEST(Expression, UnknownVariableSuggestsTheClosestName) {
  const std::vector<VariableInfo> vars = {{"depth", ValueKind::Scalar}, {"sand", ValueKind::Scalar}};
  const std::string m = message([&] { Expression::compile("gauss(dpeth, 5, 3)", vars, "f"); });
  EXPECT_NE(m.find("column 7: unknown variable 'dpeth' (did you mean 'depth'?)"), std::string::npos) << m;
  const std::string far = message([&] { Expression::compile("temperature", vars, "f"); });
  EXPECT_NE(far.find("known: depth, sand"), std::string::npos) << far;
}

TEST(Expression, UnboundVariableIsAnInputError) {
  const Expression e = Expression::compile("a + u.x", kVariables, "types.coral.fitness");
  EXPECT_EQ(e.usedVariables(), (std::vector<std::size_t>{0, 3}));
  Bindings bindings(5);
  bindings.constant(0, 1.0);
  double out = 0;
  try {
    e.evaluate(bindings, 1, &out);
    ADD_FAILURE() << "no error";
  } catch (const ExpressionError&) {
    ADD_FAILURE() << "an unbound variable is not a compile error";
  } catch (const Atoll::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("'u'"), std::string::npos) << error.what();
  }
  bindings.constant(3, Vec3(2.0, 0.0, 0.0));
  e.evaluate(bindings, 1, &out);
  EXPECT_EQ(out, 3.0);
  // b, c, v are not used: they need no binding.
  Vec3 vector;
  EXPECT_THROW(e.evaluate(bindings, 1, &vector), Atoll::InputError);
  EXPECT_THROW(Bindings(2).scalars(2, &out), Atoll::InputError);
}

TEST(Expression, ConstantsAndArraysGiveTheSameValues) {
  const std::string text = "gauss(a, 1, c) * smoothstep(-1, 1, b) + noise(u, 2) + random(v) + dot(u, v)";
  const Expression e = Expression::compile(text, kVariables, "f", 42);
  const std::size_t n = 300;
  const Inputs in(1);
  const std::vector<double> a(n, in.a[0]), b(n, in.b[0]), c(n, in.c[0]);
  const std::vector<Vec3> u(n, in.u[0]), v(n, in.v[0]);
  Bindings arrays(5), constants(5);
  arrays.scalars(0, a.data()), arrays.scalars(1, b.data()), arrays.scalars(2, c.data());
  arrays.vectors(3, u.data()), arrays.vectors(4, v.data());
  constants.constant(0, in.a[0]), constants.constant(1, in.b[0]), constants.constant(2, in.c[0]);
  constants.constant(3, in.u[0]), constants.constant(4, in.v[0]);
  std::vector<double> fromArrays(n), fromConstants(n);
  e.evaluate(arrays, n, fromArrays.data());
  e.evaluate(constants, n, fromConstants.data());
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(fromArrays[i], fromConstants[i]);
    EXPECT_EQ(fromArrays[i], fromArrays[0]);
  }
  // A folded constant expression equals the same computation at run time.
  const Expression folded = Expression::compile("gauss(0.3, 1, 2) * noise(vec(3.7, 1.2, 0), 2)", kVariables, "f", 9);
  const Expression live = Expression::compile("gauss(a, 1, 2) * noise(vec(b, 1.2, 0), 2)", kVariables, "f", 9);
  Bindings values(5);
  values.constant(0, 0.3), values.constant(1, 3.7);
  double x = 0, y = 1;
  folded.evaluate(values, 1, &x);
  live.evaluate(values, 1, &y);
  EXPECT_EQ(x, y);
}

TEST(Expression, CountsAcrossBlockBoundaries) {
  for (std::size_t n : {1, 2, 255, 256, 257, 511, 1000}) {
    const Inputs in(n, static_cast<unsigned>(n));
    const std::vector<double> out = run("a * b + length(u)", in);
    ASSERT_EQ(out.size(), n);
    for (std::size_t i = 0; i < n; ++i) expectNear(out[i], in.a[i] * in.b[i] + glm::length(in.u[i]), "block");
    const std::vector<Vec3> vectors = runVector("u * a + v", in);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) expectNear(vectors[i][k], (in.u[i] * in.a[i] + in.v[i])[k], "vector block");
  }
  const Inputs none(0);
  EXPECT_NO_THROW(run("a + 1", none));
  Bindings missing(5);
  missing.scalars(0, nullptr);
  double out = 0;
  EXPECT_THROW(Expression::compile("a", kVariables, "f").evaluate(missing, 1, &out), Atoll::InputError);
}

TEST(Expression, SameValuesWhateverTheThreadCount) {
  const Inputs in(20000);
  const std::string text = "gauss(a, 1, c) * smoothstep(-1, 1, b) + noise(u, 2) + random(v)";
  std::vector<double> one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = run(text, in, 5);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = run(text, in, 5);
  }
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) ASSERT_EQ(one[i], two[i]) << i;
}

TEST(Expression, NoiseAndRandomDependOnTheSeed) {
  const Inputs in(2000);
  const std::vector<double> n1 = run("noise(u, 0.7)", in, 1), n1again = run("noise(u, 0.7)", in, 1),
                            n2 = run("noise(u, 0.7)", in, 2);
  const std::vector<double> r1 = run("random(u)", in, 1), r1again = run("random(u)", in, 1), r2 = run("random(u)", in, 2);
  EXPECT_EQ(n1, n1again);
  EXPECT_EQ(r1, r1again);
  EXPECT_NE(n1, n2);
  EXPECT_NE(r1, r2);
  double sum = 0;
  for (std::size_t i = 0; i < r1.size(); ++i) {
    EXPECT_GE(r1[i], 0.0);
    EXPECT_LT(r1[i], 1.0);
    EXPECT_GE(n1[i], 0.0);
    EXPECT_LE(n1[i], 1.0);
    sum += r1[i];
  }
  EXPECT_NEAR(sum / static_cast<double>(r1.size()), 0.5, 0.05);
  // The same point gives the same random value; a neighbouring one another.
  Bindings bindings(5);
  bindings.constant(3, Vec3(1.0, 2.0, 3.0));
  const Expression e = Expression::compile("random(u) - random(vec(u.x, u.y, u.z))", kVariables, "f", 3);
  double d = 1;
  e.evaluate(bindings, 1, &d);
  EXPECT_EQ(d, 0.0);
  const Expression f = Expression::compile("random(u) - random(u + vec(1e-9, 0, 0))", kVariables, "f", 3);
  f.evaluate(bindings, 1, &d);
  EXPECT_NE(d, 0.0);
}

TEST(Expression, CopiesShareTheCompiledProgram) {
  const Expression e = Expression::compile("a + 1", kVariables, "f");
  Expression copy = e;
  Expression moved = std::move(copy);
  EXPECT_EQ(moved.text(), "a + 1");
  EXPECT_EQ(moved.kind(), ValueKind::Scalar);
  Bindings bindings(5);
  bindings.constant(0, 2.0);
  double out = 0;
  moved.evaluate(bindings, 1, &out);
  EXPECT_EQ(out, 3.0);
}
