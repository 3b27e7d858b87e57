// The one table of record fields (docs/extending.md, How to add a metric).
//
// Every key of a run record (runs.jsonl, summary.json), every metric derived
// from it and every event the report counts is declared here once, with its
// unit, its meaning and how it is summarised. The record writer, the report,
// compare, the sweep's objectives and (through the exported schema, `pfmc
// schema` and schema.json) the figures all read this table; none of them
// keeps a list of its own.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/simulate.hpp"

namespace pfmc {

/// Where a field's value comes from.
enum class FieldOrigin : std::uint8_t {
  result,   ///< the simulation's RunResult; record_json writes it through `write`
  run,      ///< the campaign's (run, case) identity and sampled inputs; written beside the result by run_record
  derived,  ///< not stored: computed from the record by `derive` wherever records are read (report, compare, sweep)
};

/// How the report summarises a field over the runs of a case (docs/report-schema.md).
enum class Summarised : std::uint8_t {
  none,          ///< carried for replay, figures and diagnosis; not summarised
  category,      ///< a name per run, counted per value (status_counts)
  per_run,       ///< one number per run: summary statistics; compared and a sweep objective if it has a direction
  per_parafoil,  ///< one number per parafoil: a summary per parafoil (<stem>_p<i>_<unit>) and, pooled, the CEP
  event_count,   ///< a count per run; an event of the table says what a non-zero count means
};

/// Which way a metric is better; `none` for fields that are not compared.
enum class Better : std::uint8_t { none, lower, higher };

struct RecordField {
  std::string_view name;     ///< the JSON key; ends in the unit (_m, _s, _deg) where it has one
  std::string_view unit;     ///< "m", "s", "deg", "count", "steps"; "" for names and objects
  std::string_view meaning;  ///< one line, for people and the exported schema
  FieldOrigin origin;
  Summarised summarised;
  Better better = Better::none;
  nlohmann::json (*write)(const RunResult&) = nullptr;  ///< origin result: the record value (NaN written as null)
  std::string_view derived_from = {};                   ///< origin derived: the field it is computed from
  std::string_view derivation = {};                     ///< origin derived: how, in words
  double (*derive)(const nlohmann::json& record) = nullptr;  ///< origin derived: the value, NaN if undefined
};

/// An outcome per run: the report gives its probability with intervals, compare
/// tests it, a sweep may rank by it.
struct RecordEvent {
  std::string_view name;
  std::string_view label;       ///< short, for figures
  std::string_view meaning;
  std::string_view derivation;  ///< from which record fields, in words
  bool occurrence_is_bad;
  bool (*occurred)(const nlohmann::json& record);
};

/// Every record field (result, run and derived), in table order.
std::span<const RecordField> record_fields();
/// Every event, in table order (the order of the report's figures and compare's lists).
std::span<const RecordEvent> record_events();

const RecordField* find_record_field(std::string_view name);  ///< nullptr if not in the table
const RecordEvent* find_record_event(std::string_view name);  ///< nullptr if not in the table

/// The per-run metrics (stored or derived) the report summarises, in table order.
std::vector<const RecordField*> summarised_metrics();
/// The metrics with a direction: compared, and accepted as sweep objectives, in table order.
std::vector<const RecordField*> directed_metrics();

/// A per-run metric's value in a record: the stored number or the derivation; NaN if null or absent.
double metric_value(const RecordField& f, const nlohmann::json& record);

/// The report key of parafoil i's summary of a per-parafoil field:
/// landing_error_m, 2 → landing_error_p2_m.
std::string per_parafoil_key(const RecordField& f, std::size_t i);

/// The exported schema (docs/report-schema.md §7): `pfmc schema` prints it and
/// every output folder holds it as schema.json; analysis/plots.py reads it.
nlohmann::json record_schema();

/// A number as a record writes it: NaN and ±inf become null.
nlohmann::json record_number(double v);

}  // namespace pfmc
