// The water-current modifiers of environmental objects (thesis §3.5.3): regularized Kelvinlets
// against their closed forms worked out by hand, their symmetries, far field, divergence, peak
// speeds, the curve/point equivalence, the cut-off's bound, SumFlow and the errors' fields.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <random>

#include "atoll/core/Error.h"
#include "atoll/flow/Kelvinlets.h"
#include "atoll/flow/SumFlow.h"

using namespace Atoll;
using namespace Atoll::flow;

namespace {

template <class F>
std::string errorField(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field();
  }
  return "no error";
}

void expectNear(const Vec3& got, const Vec3& want, double tol) {
  EXPECT_NEAR(got.x, want.x, tol);
  EXPECT_NEAR(got.y, want.y, tol);
  EXPECT_NEAR(got.z, want.z, tol);
}

// a = 1 / (4 pi) for mu = 1.
const double kA = 1.0 / (4.0 * std::numbers::pi);

PointKelvinlet pointBrush(KelvinletKind kind, Vec3 centre, double radius, double strength, Vec3 direction = {1, 0, 0},
                          double nu = 0.5) {
  PointKelvinlet k;
  k.kind = kind;
  k.centre = centre;
  k.radius = radius;
  k.strength = strength;
  k.direction = direction;
  k.nu = nu;
  return k;
}

Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Vec3 v(n(rng), n(rng), n(rng));
  return v / glm::length(v);
}

// Divergence by central differences.
template <class F>
double divergence(F&& f, const Vec3& p, double h) {
  double d = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 e(0.0);
    e[axis] = h;
    d += (f(p + e)[axis] - f(p - e)[axis]) / (2.0 * h);
  }
  return d;
}

}  // namespace

// mu = 1, nu = 1/4: b = a / 3, a - b = 2a / 3; eps = 1.
TEST(Kelvinlets, GrabClosedFormOnAxisOfForce) {
  // r = (2, 0, 0) || F: r_eps = sqrt(5), r r^T F = 4 F:
  // a / sqrt(5) (2/3 + (1/3) 4/5 + 1/10) = a / sqrt(5) 31/30.
  const Vec3 g = grabKelvinlet({2, 0, 0}, 1.0, {1, 0, 0}, 1.0, 0.25);
  expectNear(g, {kA / std::sqrt(5.0) * 31.0 / 30.0, 0, 0}, 1e-15);
  EXPECT_NEAR(g.x, 0.036774398076554145, 1e-15);
}

TEST(Kelvinlets, GrabClosedFormPerpendicularToForce) {
  // r = (0, 2, 0) _|_ F: r r^T F = 0: a / sqrt(5) (2/3 + 1/10) = a / sqrt(5) 23/30.
  const Vec3 g = grabKelvinlet({0, 2, 0}, 1.0, {1, 0, 0}, 1.0, 0.25);
  expectNear(g, {0.027284230830991785, 0, 0}, 1e-15);
}

TEST(Kelvinlets, GrabClosedFormOblique) {
  // r = (1, 1, 0), F = x: r_eps = sqrt(3), r.F = 1:
  // x: a / sqrt(3) (2/3 + 1/9 + 1/6) = a / sqrt(3) 17/18; y: a / sqrt(3) (1/9).
  const Vec3 g = grabKelvinlet({1, 1, 0}, 1.0, {1, 0, 0}, 1.0, 0.25);
  expectNear(g, {0.04339162602856697, 0.005104897179831408, 0}, 1e-15);
  // mu scales the field by 1 / mu.
  expectNear(grabKelvinlet({1, 1, 0}, 1.0, {1, 0, 0}, 4.0, 0.25), g / 4.0, 1e-15);
}

TEST(Kelvinlets, GrabAtCentre) {
  // g(0) = ((a - b) / eps + a / (2 eps)) F; nu = 1/4, eps = 2: a (2/3 + 1/2) / 2 F.
  expectNear(grabKelvinlet({0, 0, 0}, 2.0, {0, 3, 0}, 1.0, 0.25), {0, kA * (7.0 / 6.0) / 2.0 * 3.0, 0}, 1e-15);
}

TEST(Kelvinlets, ScaleClosedForm) {
  // r = (2, 0, 0), eps = 1, s = 1, nu = 1/4: 2b - a = -a/3;
  // 1 / (5 sqrt(5)) + 3 / (2 25 sqrt(5)) = 13 / (50 sqrt(5)); times r_x = 2: -13 a / (75 sqrt(5)).
  const Vec3 s = scaleKelvinlet({2, 0, 0}, 1.0, 1.0, 1.0, 0.25);
  expectNear(s, {-0.006168608709615534, 0, 0}, 1e-16);
  // Linear in s; zero for an incompressible medium (2b - a = 0).
  expectNear(scaleKelvinlet({2, 0, 0}, 1.0, -3.0, 1.0, 0.25), -3.0 * s, 1e-16);
  expectNear(scaleKelvinlet({2, 1, 0}, 1.0, 1.0, 1.0, 0.5), {0, 0, 0}, 1e-18);
}

TEST(Kelvinlets, ScaleTermIsGrabDivergence) {
  // div g_eps = (2b - a)(1 / r_eps^3 + 3 eps^2 / (2 r_eps^5)) r.F: the paper's scale term, which
  // the thesis misprints. Zero for nu = 0.5 (the grab brush is then incompressible).
  std::mt19937 rng(3);
  const Vec3 F(0.3, -1.2, 0.7);
  for (double nu : {0.0, 0.25, 0.4, 0.5}) {
    for (int i = 0; i < 10; ++i) {
      const Vec3 p = randomUnit(rng) * (0.2 + 0.5 * i);
      const double div = divergence([&](const Vec3& q) { return grabKelvinlet(q, 0.8, F, 1.0, nu); }, p, 1e-4);
      const double want = glm::dot(scaleKelvinlet(p, 0.8, 1.0, 1.0, nu), F);
      EXPECT_NEAR(div, want, 1e-7) << "nu " << nu << " p " << p.x << " " << p.y << " " << p.z;
      if (nu == 0.5) {
        EXPECT_NEAR(div, 0.0, 1e-7);
      }
    }
  }
}

TEST(Kelvinlets, Symmetries) {
  std::mt19937 rng(7);
  const Vec3 F(1.0, 2.0, -0.5);
  for (int i = 0; i < 20; ++i) {
    const Vec3 r = randomUnit(rng) * (0.1 + i);
    // Grab: even in r.
    expectNear(grabKelvinlet(-r, 1.3, F, 1.0, 0.3), grabKelvinlet(r, 1.3, F, 1.0, 0.3), 1e-15);
    // Scale: odd and radial.
    const Vec3 s = scaleKelvinlet(r, 1.3, 2.0, 1.0, 0.3);
    expectNear(scaleKelvinlet(-r, 1.3, 2.0, 1.0, 0.3), -s, 1e-15);
    EXPECT_NEAR(glm::length(glm::cross(s, r)), 0.0, 1e-15 * glm::length(r));
  }
}

TEST(Kelvinlets, GrabFarFieldDecaysLikeOneOverDistance) {
  for (const Vec3 dir : {Vec3(1, 0, 0), Vec3(0, 1, 0), glm::normalize(Vec3(1, 1, 1))}) {
    const Vec3 F(1, 0, 0);
    const double R = 1e4;
    const double ratio =
        glm::length(grabKelvinlet(2.0 * R * dir, 1.0, F, 1.0, 0.3)) / glm::length(grabKelvinlet(R * dir, 1.0, F, 1.0, 0.3));
    EXPECT_NEAR(ratio, 0.5, 1e-6);
  }
}

TEST(Kelvinlets, ScalePeakConstants) {
  EXPECT_NEAR(scaleKelvinletPeakRadius(), 0.5715382452028199, 1e-15);
  EXPECT_NEAR(scaleKelvinletPeakShape(), 0.7969341999721593, 1e-15);
}

TEST(KelvinletFlow, GrabPeakSpeedAtCentreEqualsStrength) {
  for (double nu : {0.0, 0.3, 0.5}) {
    const Vec3 c(10, -4, 0);
    KelvinletFlow flow({pointBrush(KelvinletKind::Grab, c, 3.0, 0.7, {0, 2, 0}, nu)}, {});
    expectNear(flow.velocity(c), {0, 0.7, 0}, 1e-14);
    // Nowhere faster.
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> d(0.0, 20.0);
    for (int i = 0; i < 500; ++i) EXPECT_LE(glm::length(flow.velocity(c + randomUnit(rng) * d(rng))), 0.7 * (1 + 1e-12));
  }
}

TEST(KelvinletFlow, ScalePeakSpeedEqualsStrength) {
  const Vec3 c(1, 2, 0);
  const double eps = 2.5;
  KelvinletFlow flow({pointBrush(KelvinletKind::Scale, c, eps, 0.4, {1, 0, 0}, 0.3)}, {});
  EXPECT_NEAR(glm::length(flow.velocity(c)), 0.0, 1e-15);
  // Scan a ray: the maximum is 0.4 m/s at 0.5715 eps.
  double best = 0.0, at = 0.0;
  for (int i = 1; i <= 100000; ++i) {
    const double rho = i * 1e-4 * eps * 3.0;
    const double v = glm::length(flow.velocity(c + Vec3(0, rho, 0)));
    if (v > best) best = v, at = rho;
  }
  EXPECT_NEAR(best, 0.4, 1e-8);
  EXPECT_NEAR(glm::length(flow.velocity(c + Vec3(0, 0, scaleKelvinletPeakRadius() * eps))), 0.4, 1e-15);
  EXPECT_NEAR(at / eps, 0.5715, 1e-3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(0.0, 10.0);
  for (int i = 0; i < 500; ++i) EXPECT_LE(glm::length(flow.velocity(c + randomUnit(rng) * d(rng))), 0.4 * (1 + 1e-12));
}

TEST(KelvinletFlow, PositiveScalePushesAway) {
  const Vec3 c(0, 0, 0);
  KelvinletFlow out({pointBrush(KelvinletKind::Scale, c, 1.0, 0.5)}, {});
  KelvinletFlow in({pointBrush(KelvinletKind::Scale, c, 1.0, -0.5)}, {});
  std::mt19937 rng(2);
  for (int i = 0; i < 50; ++i) {
    const Vec3 p = randomUnit(rng) * (0.05 + 0.2 * i);
    EXPECT_GT(glm::dot(out.velocity(p), p), 0.0);
    EXPECT_LT(glm::dot(in.velocity(p), p), 0.0);
  }
}

TEST(KelvinletFlow, MatchesThesisClosedFormsWithSolvedForce) {
  // u_o(p) = s_eps(q - p) + g_eps(p - q) with s and F solved from the peak speeds.
  const double mu = 2.0, nu = 0.3, eps = 1.7, a = 1.0 / (4.0 * std::numbers::pi * mu), b = a / (4.0 * (1.0 - nu));
  const Vec3 q(3, 1, 0), dir = glm::normalize(Vec3(1, -1, 0));
  PointKelvinlet grab = pointBrush(KelvinletKind::Grab, q, eps, 0.9, dir * 5.0, nu);
  PointKelvinlet scale = pointBrush(KelvinletKind::Scale, q, eps, 0.6, dir, nu);
  grab.mu = scale.mu = mu;
  KelvinletFlow flow({grab, scale}, {}, 0.0);
  const Vec3 F = dir * (0.9 * eps / (1.5 * a - b));
  const double s = 0.6 * eps * eps / (scaleKelvinletPeakShape() * (a - 2.0 * b));
  for (const Vec3 p : {Vec3(3.5, 2, 0), Vec3(-1, 0, 0), Vec3(3, 1.2, 0.4)})
    expectNear(flow.velocity(p), scaleKelvinlet(q - p, eps, s, mu, nu) + grabKelvinlet(p - q, eps, F, mu, nu), 1e-14);
}

TEST(KelvinletFlow, PlanarInputsGivePlanarCurrents) {
  CurveKelvinlet reef;
  reef.polyline = {{0, 0, 0}, {5, 3, 0}, {9, -2, 0}};
  KelvinletFlow flow({pointBrush(KelvinletKind::Grab, {1, 1, 0}, 2.0, 0.3, {1, 1, 0}),
                      pointBrush(KelvinletKind::Scale, {4, -1, 0}, 1.0, 0.3, {1, 0, 0}, 0.2)},
                     {reef});
  for (const Vec3 p : {Vec3(2, 2, 0), Vec3(-3, 7, 0), Vec3(6, 0.5, 0)}) EXPECT_EQ(flow.velocity(p).z, 0.0);
}

TEST(KelvinletFlow, CurveOnLongSegmentEqualsPointAtClosestPoint) {
  for (KelvinletKind kind : {KelvinletKind::Grab, KelvinletKind::Scale}) {
    CurveKelvinlet line;
    line.polyline = {{-1000, 0, 0}, {1000, 0, 0}};
    line.kind = kind;
    line.radius = 1.5;
    line.strength = 0.8;
    line.nu = 0.35;
    KelvinletFlow curve({}, {line});
    const Vec3 p(3, 2, 0.5);
    KelvinletFlow point({pointBrush(kind, {3, 0, 0}, 1.5, 0.8, {1, 0, 0}, 0.35)}, {});
    expectNear(curve.velocity(p), point.velocity(p), 1e-12);  // the closest point, rounded
    EXPECT_GT(glm::length(curve.velocity(p)), 0.01);
  }
}

TEST(KelvinletFlow, CurveUsesTangentOfClosestSegmentInDrawingOrder) {
  CurveKelvinlet bend;
  bend.polyline = {{0, 0, 0}, {10, 0, 0}, {10, 0, 0}, {10, 10, 0}};  // a repeated point is dropped
  bend.radius = 1.0;
  bend.strength = 0.5;
  KelvinletFlow flow({}, {bend});
  expectNear(flow.velocity({5, 0, 0}), {0.5, 0, 0}, 1e-14);
  expectNear(flow.velocity({10, 5, 0}), {0, 0.5, 0}, 1e-14);
  // Beyond the end, the closest point is the end point.
  KelvinletFlow atEnd({pointBrush(KelvinletKind::Grab, {10, 10, 0}, 1.0, 0.5, {0, 1, 0})}, {});
  expectNear(flow.velocity({11, 13, 0}), atEnd.velocity({11, 13, 0}), 1e-15);
  // Drawn the other way, the grab reverses.
  std::reverse(bend.polyline.begin(), bend.polyline.end());
  expectNear(KelvinletFlow({}, {bend}).velocity({5, 0, 0}), {-0.5, 0, 0}, 1e-14);
}

TEST(KelvinletFlow, CutoffRadiusAndBound) {
  const double tau = 1e-3, eps = 2.0;
  // Grab, nu = 0.5: the largest eigenvalue over its peak is eps / r_eps: R = eps sqrt(1 / tau^2 - 1).
  KelvinletFlow grab({pointBrush(KelvinletKind::Grab, {0, 0, 0}, eps, 1.0)}, {}, tau);
  EXPECT_NEAR(grab.pointCutoff(0), eps * std::sqrt(1.0 / (tau * tau) - 1.0), 1e-6);
  KelvinletFlow scale({pointBrush(KelvinletKind::Scale, {0, 0, 0}, eps, 1.0)}, {}, tau);
  const double R = scale.pointCutoff(0);
  // Scale: the far field over the peak is ~ eps^2 / (C rho^2): R ~ eps / sqrt(C tau).
  EXPECT_NEAR(R / (eps / std::sqrt(0.7969341999721593 * tau)), 1.0, 0.01);
  EXPECT_EQ(KelvinletFlow({pointBrush(KelvinletKind::Grab, {0, 0, 0}, eps, 1.0)}, {}, 0.0).pointCutoff(0),
            std::numeric_limits<double>::infinity());

  // Against the uncut field, per Kelvinlet the velocity changes by < tau |strength|.
  for (KelvinletKind kind : {KelvinletKind::Grab, KelvinletKind::Scale}) {
    for (double nu : {0.0, 0.5}) {
      const std::vector<PointKelvinlet> pts{pointBrush(kind, {0, 0, 0}, eps, 1.0, {1, 0, 0}, nu),
                                            pointBrush(kind, {5, 5, 0}, eps, -2.0, {0, 1, 0}, nu)};
      CurveKelvinlet c;
      c.polyline = {{-5, 0, 0}, {0, 8, 0}};
      c.kind = kind;
      c.radius = eps;
      c.strength = 0.5;
      c.nu = nu;
      KelvinletFlow cut(pts, {c}, tau), exact(pts, {c}, 0.0);
      const double Rk = cut.pointCutoff(0);
      EXPECT_GT(Rk, 0.0);
      double worst = 0.0;
      for (double f : {0.5, 0.99, 0.999999, 1.000001, 1.01, 2.0, 10.0})
        for (const Vec3 dir : {Vec3(1, 0, 0), Vec3(0, 1, 0), glm::normalize(Vec3(1, 1, 0))}) {
          const Vec3 p = dir * (f * Rk);
          const double diff = glm::length(cut.velocity(p) - exact.velocity(p));
          worst = std::max(worst, diff);
          EXPECT_LT(diff, tau * (1.0 + 2.0 + 0.5));
        }
      // Just beyond its cut-off along the force, a Kelvinlet's speed is at the bound.
      KelvinletFlow one({pts[0]}, {}, 0.0);
      const double edge = glm::length(one.velocity(Vec3(Rk * 1.000001, 0, 0)));
      EXPECT_LE(edge, tau * (1 + 1e-9));
      EXPECT_GT(edge, 0.99 * tau);
      EXPECT_GT(worst, 0.0);
    }
  }
}

TEST(KelvinletFlow, SeveralKelvinletsSum) {
  const PointKelvinlet k1 = pointBrush(KelvinletKind::Grab, {0, 0, 0}, 1.0, 0.3, {0, 1, 0});
  const PointKelvinlet k2 = pointBrush(KelvinletKind::Scale, {2, 1, 0}, 0.5, 0.2);
  KelvinletFlow both({k1, k2}, {}), one({k1}, {}), two({k2}, {});
  const Vec3 p(1, 0.4, 0);
  expectNear(both.velocity(p), one.velocity(p) + two.velocity(p), 1e-16);
  expectNear(KelvinletFlow({}, {}).velocity(p), {0, 0, 0}, 0.0);
}

TEST(SumFlow, SumsTheFields) {
  auto user = std::make_shared<UniformFlow>(Vec3(0.2, 0, 0));
  auto objects = std::make_shared<KelvinletFlow>(
      std::vector<PointKelvinlet>{pointBrush(KelvinletKind::Grab, {0, 0, 0}, 1.0, 0.3, {0, 1, 0})},
      std::vector<CurveKelvinlet>{});
  SumFlow sum({user, std::make_shared<UniformFlow>(Vec3(0, 0, -0.1)), objects});
  for (const Vec3 p : {Vec3(0, 0, 0), Vec3(3, -1, 0)})
    expectNear(sum.velocity(p), Vec3(0.2, 0, -0.1) + objects->velocity(p), 1e-16);
  expectNear(SumFlow({}).velocity({1, 2, 3}), {0, 0, 0}, 0.0);
  EXPECT_EQ(errorField([&] { SumFlow({user, nullptr}); }), "fields[1]");
}

TEST(Kelvinlets, ErrorsNameTheField) {
  const Vec3 o(0.0);
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(errorField([&] { grabKelvinlet(o, 0.0, {1, 0, 0}, 1, 0.5); }), "radius");
  EXPECT_EQ(errorField([&] { grabKelvinlet(o, 1.0, {1, 0, 0}, 0, 0.5); }), "mu");
  EXPECT_EQ(errorField([&] { grabKelvinlet(o, 1.0, {1, 0, 0}, 1, 0.6); }), "nu");
  EXPECT_EQ(errorField([&] { grabKelvinlet(o, 1.0, {nan, 0, 0}, 1, 0.5); }), "force");
  EXPECT_EQ(errorField([&] { grabKelvinlet({inf, 0, 0}, 1.0, {1, 0, 0}, 1, 0.5); }), "r");
  EXPECT_EQ(errorField([&] { scaleKelvinlet(o, nan, 1, 1, 0.5); }), "radius");
  EXPECT_EQ(errorField([&] { scaleKelvinlet(o, 1, nan, 1, 0.5); }), "s");
  EXPECT_EQ(errorField([&] { scaleKelvinlet(o, 1, 1, 1, -0.1); }), "nu");

  auto point = [&](auto edit) {
    return errorField([&] {
      PointKelvinlet k = pointBrush(KelvinletKind::Grab, o, 1.0, 0.1);
      edit(k);
      KelvinletFlow({pointBrush(KelvinletKind::Scale, o, 1.0, 0.1), k}, {});
    });
  };
  EXPECT_EQ(point([](PointKelvinlet& k) { k.radius = 0.0; }), "points[1].radius");
  EXPECT_EQ(point([](PointKelvinlet& k) { k.radius = -1.0; }), "points[1].radius");
  EXPECT_EQ(point([&](PointKelvinlet& k) { k.radius = inf; }), "points[1].radius");
  EXPECT_EQ(point([&](PointKelvinlet& k) { k.radius = nan; }), "points[1].radius");
  EXPECT_EQ(point([&](PointKelvinlet& k) { k.strength = nan; }), "points[1].strength");
  EXPECT_EQ(point([&](PointKelvinlet& k) { k.strength = -inf; }), "points[1].strength");
  EXPECT_EQ(point([](PointKelvinlet& k) { k.mu = 0.0; }), "points[1].mu");
  EXPECT_EQ(point([](PointKelvinlet& k) { k.nu = 0.51; }), "points[1].nu");
  EXPECT_EQ(point([&](PointKelvinlet& k) { k.nu = nan; }), "points[1].nu");
  EXPECT_EQ(point([](PointKelvinlet& k) { k.direction = Vec3(0.0); }), "points[1].direction");
  EXPECT_EQ(point([&](PointKelvinlet& k) { k.direction.y = nan; }), "points[1].direction");
  EXPECT_EQ(point([&](PointKelvinlet& k) { k.centre.z = nan; }), "points[1].centre");
  EXPECT_EQ(point([](PointKelvinlet& k) { k.strength = -0.3; }), "no error");
  // A scale Kelvinlet needs no direction.
  EXPECT_EQ(point([](PointKelvinlet& k) { k.kind = KelvinletKind::Scale, k.direction = Vec3(0.0); }), "no error");

  auto curve = [&](auto edit) {
    return errorField([&] {
      CurveKelvinlet c;
      c.polyline = {{0, 0, 0}, {1, 0, 0}, {2, 1, 0}};
      edit(c);
      KelvinletFlow({}, {c});
    });
  };
  EXPECT_EQ(curve([](CurveKelvinlet& c) { c.polyline.resize(1); }), "curves[0].polyline");
  EXPECT_EQ(curve([](CurveKelvinlet& c) { c.polyline = {{1, 1, 1}, {1, 1, 1}}; }), "curves[0].polyline");
  EXPECT_EQ(curve([&](CurveKelvinlet& c) { c.polyline[1].x = nan; }), "curves[0].polyline[1]");
  EXPECT_EQ(curve([](CurveKelvinlet& c) { c.radius = 0.0; }), "curves[0].radius");
  EXPECT_EQ(curve([&](CurveKelvinlet& c) { c.strength = inf; }), "curves[0].strength");
  EXPECT_EQ(curve([](CurveKelvinlet& c) { c.nu = -0.01; }), "curves[0].nu");
  EXPECT_EQ(curve([](CurveKelvinlet& c) { c.mu = -1.0; }), "curves[0].mu");
  EXPECT_EQ(curve([](CurveKelvinlet&) {}), "no error");

  EXPECT_EQ(errorField([] { KelvinletFlow({}, {}, 1.0); }), "cutoffFraction");
  EXPECT_EQ(errorField([] { KelvinletFlow({}, {}, -1e-3); }), "cutoffFraction");
  EXPECT_EQ(errorField([&] { KelvinletFlow({}, {}, nan); }), "cutoffFraction");
}

namespace {

TEST(KelvinletFlow, ManyPointsSumToTheSameBitsAsEachOnItsOwn) {
  // With many point Kelvinlets the flow looks them up by where they reach; the sum must be the
  // one of every Kelvinlet on its own, in order, to the bit.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> at(0.0, 1000.0), radius(2.0, 20.0), speed(-0.3, 0.3);
  std::vector<Atoll::flow::PointKelvinlet> points;
  for (int k = 0; k < 300; ++k) {
    Atoll::flow::PointKelvinlet p;
    p.centre = {at(rng), at(rng), 0.0};
    p.kind = k % 3 == 0 ? Atoll::flow::KelvinletKind::Grab : Atoll::flow::KelvinletKind::Scale;
    p.radius = radius(rng);
    p.strength = speed(rng);
    p.direction = {1.0, 0.5, 0.0};
    points.push_back(p);
  }
  const Atoll::flow::KelvinletFlow all(points, {});
  std::vector<Atoll::flow::KelvinletFlow> each;
  for (const auto& p : points)
    each.emplace_back(std::vector<Atoll::flow::PointKelvinlet>{p}, std::vector<Atoll::flow::CurveKelvinlet>{});
  for (int s = 0; s < 400; ++s) {
    const Atoll::Vec3 p(at(rng) * 1.2 - 100.0, at(rng) * 1.2 - 100.0, 0.0);
    Atoll::Vec3 sum(0.0);
    for (const auto& f : each) sum += f.velocity(p);
    EXPECT_EQ(all.velocity(p), sum) << s;
  }
}

}  // namespace
