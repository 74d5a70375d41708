#pragma once
/// @file FlowFields.h
/// @brief Every velocity field v_fluid of eq. 5.10, one header each: the interface and the
/// uniform flow (FlowField.h), analytic meanders (MeanderFlow.h), user strokes (StrokeFlow.h),
/// dense grids (GridFlow.h), the terrain-warped wind (TerrainWind.h), the stable-fluids
/// solver (StableFluids.h), the environmental objects' Kelvinlets (Kelvinlets.h) and sums of
/// fields (SumFlow.h). Include the one you need; this header gathers them all.
#include "atoll/flow/FlowField.h"
#include "atoll/flow/GridFlow.h"
#include "atoll/flow/Kelvinlets.h"
#include "atoll/flow/MeanderFlow.h"
#include "atoll/flow/StableFluids.h"
#include "atoll/flow/StrokeFlow.h"
#include "atoll/flow/SumFlow.h"
#include "atoll/flow/TerrainWind.h"
