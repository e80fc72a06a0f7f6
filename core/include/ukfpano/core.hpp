#pragma once
/// ukfpano::core: what every other library shares (contracts, results, images, timing,
/// a parallel loop).
#include "ukfpano/core/bounded_queue.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/image.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/result.hpp"
#include "ukfpano/core/stopwatch.hpp"
