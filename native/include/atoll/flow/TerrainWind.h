#pragma once
/// @file TerrainWind.h
/// @brief The terrain-warped wind of Desertscape (Paris et al. 2019, thesis §3.5.3): a prevailing
/// wind sped up over relief (Venturi) and turned along the contour lines of the smoothed heights.
/// The same model is the ecosystem's currents.
#include <vector>

#include "atoll/core/Grid.h"
#include "atoll/core/Grid3.h"
#include "atoll/flow/FlowField.h"

namespace Atoll::flow {

/// @brief One smoothing scale of the terrain-warped wind.
struct WindScale {
  double radius;     ///< radius of the Gaussian smoothing of the heights [m]; sigma = radius / 2
  double weight;     ///< c_i [1]
  double deviation;  ///< k_i, deviation coefficient [1]
};

/// @brief Parameters of TerrainWindFlow (thesis §3.5.3, after Paris et al. 2019).
struct TerrainWindParams {
  Vec2 prevailingWind{10.0, 0.0};  ///< a: prevailing wind (direction and speed) [m/s]
  double venturi =
      0.005;  ///< k_w: speed-up per metre of height above referenceHeight [1/m], >= 0 (our default; the thesis gives none)
  double referenceHeight = 0.0;  ///< height where the speed is |a| [m] (the water level for currents)
  /// @brief The two scales of the thesis and of Desertscape: radii 200 m and 50 m, weights 0.8
  /// and 0.2, deviation coefficients 30 and 5.
  std::vector<WindScale> scales{{200.0, 0.8, 30.0}, {50.0, 0.2, 5.0}};
  /// @brief True: keep the Venturi speed |v| and take only the direction from the warp (the
  /// warp turns the wind without speeding it up k_i-fold on steep slopes); false: the sum of
  /// §3.5.3 as it stands.
  bool preserveSpeed = true;
};

/// @brief The terrain-warped wind of Desertscape (Paris et al. 2019) as the thesis writes it (§3.5.3):
///   v(p)   = a (1 + k_w |H(p) - referenceHeight|)                                 (Venturi)
///   W(p)   = sum_i c_i Phi_i . v,
///   Phi_i . v = (1 - alpha_i) v + alpha_i k_i |v| grad(H~_i)^perp(p),   alpha_i = min(|grad H~_i(p)|, 1),
/// H~_i the heights smoothed by a Gaussian of sigma_i = radius_i / 2 (truncated at 3 sigma,
/// borders clamped), grad by central differences, grad^perp = (-dH/dy, dH/dx) turned so that
/// it points downwind (grad^perp . a >= 0): the wind is turned along the contour lines, around
/// relief. The thesis' k_i grad^perp is a slope [1]; it is multiplied by |v| here so that both
/// terms are velocities. alpha is clamped to 1 (slopes above 45 degrees warp fully). With
/// preserveSpeed, W is rescaled to |v|. The field is horizontal (W_z = 0) and the same at every
/// altitude; it is computed at the height-field samples and interpolated bilinearly (clamped
/// beyond the border). On flat ground at referenceHeight it is exactly a.
class TerrainWindFlow final : public FlowField {
 public:
  /// @param heights the terrain height field [m] (at least 2 x 2 finite samples).
  /// @throws InputError naming the field for a bad grid or parameters (non-finite wind, negative
  /// venturi, no scale, non-positive radius, non-finite weight or deviation).
  explicit TerrainWindFlow(const Grid<float>& heights, const TerrainWindParams& params = {});
  Vec3 velocity(const Vec3& p) const override;
  /// @brief W at height-field sample (i, j) [m/s].
  Vec2 windAt(int i, int j) const { return wind_(i, j); }
  /// @brief W at every sample of `geometry` (the same at every altitude) [m/s], e.g. to save as
  /// a VDB vector grid or to feed a GridFlow.
  Grid3<Vec3> toGrid(const Grid3Geometry& geometry) const;

 private:
  Grid<Vec2> wind_;
};

}  // namespace Atoll::flow
