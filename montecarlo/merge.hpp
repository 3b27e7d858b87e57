// Joins the folders of a sharded campaign (`pfmc campaign --shard I/N`) into
// the folder one process would have written: the same runs.jsonl bytes, and
// the campaign.json (and sweep.json) that replay and the report read.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pfmc {

struct MergedShard {
  std::string dir;
  std::uint64_t index = 0, count = 0;     ///< the shard's I/N
  std::uint64_t first_run = 0, end_run = 0;
};

struct MergeResult {
  nlohmann::json header;              ///< the merged runs header: a shard's without "shard"
  std::uint64_t runs = 0;             ///< runs per case of the whole campaign
  std::vector<MergedShard> shards;    ///< in run order
  bool sweep = false;                 ///< the shards are a sweep's (they hold sweep.json)
  bool rerun = false;                 ///< out_dir held this merge's runs.jsonl already (a merge run again)
};

/// Checks that `dirs` are the shards of one campaign and together hold each
/// of its runs exactly once, then writes out_dir/runs.jsonl (the header
/// without its "shard" object, then every shard's records in run order,
/// synced and renamed into place), campaign.json and, for a sweep,
/// sweep.json. Each shard folder is locked while it is read, so a shard still
/// running is refused. Throws Error (bad_input), naming the folder and what
/// is wrong, for: a folder that is not a shard or does not exist, a shard
/// that is incomplete (it can be resumed), a shard of another campaign (its
/// header differs in a key other than "shard" and the build's provenance, or
/// in the model hash, or its campaign.json differs), runs no shard holds,
/// runs two shards hold, and an out_dir that is one of the shards, holds
/// other files, or holds a runs.jsonl that is not this merge's (one that is,
/// from a merge that stopped after writing it, is kept: the merge finishes).
/// Nothing is written before every check has passed; `lock_out` is called
/// then, to take out_dir's lock (it creates the folder).
MergeResult merge_shards(const std::vector<std::string>& dirs, const std::string& out_dir, const std::string& command,
                         const std::function<void()>& lock_out);

}  // namespace pfmc
