// Seeded random streams (docs/campaign.md §3). Every stream is an mt19937_64 seeded
// through boost::random::seed_seq from (campaign seed, run index, stream tag,
// sub-index), split into 32-bit words. No stream is global.
#pragma once

#include <cstdint>

#include <boost/random/mersenne_twister.hpp>

#include "core/scenario.hpp"

namespace pfmc {

using Engine = boost::random::mt19937_64;

/// The engine of stream (seed, run, tag, sub). Neighbouring seeds or runs give
/// unrelated streams because seed_seq mixes all six words.
Engine make_engine(std::uint64_t campaign_seed, std::uint64_t run_index, StreamTag tag,
                   std::uint32_t sub_index);

}  // namespace pfmc
