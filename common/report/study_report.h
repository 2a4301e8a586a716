#pragma once
/// The report of a study of the paper's zone (`updraft study`): per variant the zone's
/// headline figures and which of the paper's three findings it reproduces, which variants
/// reproduce each, the one that comes closest to all three (distance_to_paper), and, for a
/// finding no variant reproduces, which came nearest and what holds it back.

#include <string>
#include <vector>

#include "experiment/study.h"

namespace updraft::report {

struct StudyRow {
  const experiment::StudyVariantSpec* variant = nullptr;
  results::SweepResults results;
  experiment::ZoneSummary zones;
};

/// Writes <root>/study.md, study.json and zones.csv. `how` says how the variants were
/// swept ("in process", "through the farm as one sweep, 2 workers").
void write_study_report(const experiment::StudySpec& study, const std::vector<StudyRow>& rows, const std::string& root,
                        const std::string& how);

/// The report of a study whose variants train detectors (their learned block): each
/// variant's chosen run's validation figures, sorted by its cost, into study.md and
/// study.json; returns the index of the best variant (the least cost).
std::size_t write_learned_study_report(const experiment::StudySpec& study, const std::vector<StudyRow>& rows,
                                       const std::string& root, const std::string& how);

/// The text of study.md (for tests).
std::string render_study_report(const experiment::StudySpec& study, const std::vector<StudyRow>& rows,
                                 const std::string& how);

}  // namespace updraft::report
