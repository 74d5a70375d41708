#pragma once
/// @file ErosionCoupling.h
/// @brief What the ecosystem and particle erosion (thesis ch. 5) give each other when a scene
/// alternates them (pipeline/EcosystemRun.h): the objects' materials make the ground harder or
/// softer for the erosion, and the sediment an erosion pass deposits becomes a steady supply of
/// a material of the ecosystem (the sand it lies as). The currents W the ecosystem computed are
/// the erosion's third link: the pipeline hands them to its water flow as they are.
///
/// Hardness. A material m of the definitions has an erosion hardness factor h_m (> 0, 1 changes
/// nothing). Where its amount is M_m(p), it covers the ground by the fraction
///   c_m(p) = M_m / (M_m + M_half)                      (0 without it, 1/2 at M_half, -> 1)
/// and the ground's hardness is the product of the factors, each weighted by its cover:
///   hardness(p) = prod_m h_m ^ c_m(p)
/// so a bare ground keeps hardness 1, a ground thick with coral (h = 2) tends to 2, and with sand
/// (h = 0.5) to 0.5; a negative amount (absorption below zero) counts as none.
///
/// Sediment. An erosion pass that deposited a height d(p) [m] of sediment supplies the material
/// at the rate r d(p) [amount/(m^2 s)], r [amount/(m^3 s)]: a steady source of eq. 3.7, so that at
/// steady state, far from any transport, the sediment's material is r d / k (k its decay rate).
#include "atoll/core/Grid.h"
#include "atoll/ecosystem/Definitions.h"

namespace Atoll::ecosystem {

struct Environment;

/// @brief The ground's erosion hardness on the environment's grid (see the file comment).
/// @param halfCover M_half [amount/m^2], > 0 and finite: the amount that covers half the ground.
/// @throws InputError "cover" for a bad halfCover, "materials" when the environment does not
/// have one field per material of the definitions.
Grid<float> groundHardness(const Environment& env, const Definitions& definitions, double halfCover);

/// @brief The supply r d(p) [amount/(m^2 s)] of the sediment deposited d(p) [m] (see the file
/// comment); negative or non-finite deposits count as none.
/// @throws InputError "rate" when r is negative or not finite.
Grid<double> sedimentSupply(const Grid<float>& deposition, double rate);

}  // namespace Atoll::ecosystem
