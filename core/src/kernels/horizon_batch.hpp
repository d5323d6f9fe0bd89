#pragma once
// The online horizon and offline episode kernels compiled once per instruction set, and the
// calls that pick one.

#include <cstdint>

#include "cdnc/kernels/simd.hpp"
#include "kernels/episode_kernel.hpp"
#include "kernels/horizon_kernel.hpp"

namespace cdnc::detail {

//! The particles of a fixed batch scored by queue_stream on `path` (resolved and supported),
//! on this thread (several threads may share the batch).
void evaluate_horizons(SimdPath path, const HorizonProblem& problem, const HorizonBatch& batch,
                       std::uint64_t& advances);

//! queue_stream with simd_lanes(path) lanes on `path` (resolved and supported): the particles
//! thread `stream` scores of the queue's, until it has finished.
void evaluate_queue(SimdPath path, const HorizonProblem& problem, ParticleQueue& queue, int stream,
                    std::uint64_t& advances);

//! episode_stream with simd_lanes(path) lanes on `path` (resolved and supported).
void evaluate_episodes(SimdPath path, const EpisodeProblem& problem, const HorizonBatch& batch,
                       std::uint64_t& advances);

//! advance() of the prediction model on `path` for simd_lanes(path) robots: the batch benchmark.
void advance_batch(SimdPath path, const PredictionModel& model, double* state, const double* torques);

}  // namespace cdnc::detail
