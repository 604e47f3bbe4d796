#pragma once
// A synthetic part report for the tests (unit and browser): one aircraft part with 24 rivets on
// a 6 x 4 grid (two without a position), 25 measurements over two devices and three
// calibration versions, one rivet re-measured after rework and one without a head; a control
// chart per device and one of rivet R0005 across 19 other aircraft with a rule-1 and a rule-2
// violation (limits and rules by core::BuildIndividualsChart, as rivetd computes them). The
// statistics are computed from the measurements here the way core/stats/part_statistics.h says, so
// that the page a person looks at is self-consistent; the tests compare the page with these
// inputs, not with constants.
#include "clients/report/part_report.h"

namespace rivet::report {

// `thumbnails`: give some worst rivets a small synthetic overlay PNG (the others get none).
PartReportInput SamplePartReport(bool thumbnails = true);

}  // namespace rivet::report
