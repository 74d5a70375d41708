#pragma once
/// @file FlowFields.h
/// @brief Every velocity field v_fluid of eq. 5.10, one header each: the interface and the
/// uniform flow (FlowField.h), analytic meanders (MeanderFlow.h), user strokes (StrokeFlow.h),
/// dense grids (GridFlow.h), the terrain-warped wind (TerrainWind.h) and the stable-fluids
/// solver (StableFluids.h). Include the one you need; this header gathers them all.
#include "atoll/flow/FlowField.h"
#include "atoll/flow/GridFlow.h"
#include "atoll/flow/MeanderFlow.h"
#include "atoll/flow/StableFluids.h"
#include "atoll/flow/StrokeFlow.h"
#include "atoll/flow/TerrainWind.h"
