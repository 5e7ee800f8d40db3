#pragma once
// What a suite leaves for CI besides its run folders: the JUnit XML that CI
// servers read (one testsuite, a testcase a scenario with its time, a
// failure listing each failed expectation, system-out with the run
// folder's path; tests/junit/junit.xsd is the schema it keeps to) and
// report.html, a static page with no server or network behind it: a table
// of the scenarios and their expectations, each run's figures, its video,
// and links to its log.csv and summary.json, all by relative paths.

#include <string>

#include "src/suite.hpp"

namespace nmpc {

// `timestamp` is the suite's start, ISO 8601 without a zone
// (2026-12-17T18:05:00), `hostname` the machine's.
std::string SuiteJunitXml(const SuiteResult& result, const std::string& timestamp, const std::string& hostname);

// The page for `result`, to be written as OUT/report.html (the run folders
// are OUT/<name>).
std::string SuiteReportHtml(const SuiteResult& result, const std::string& out_dir, const std::string& timestamp);

// Text for XML and HTML alike: & < > " ' escaped, and characters XML 1.0
// cannot hold (control characters but tab, newline and return) as U+FFFD.
std::string XmlEscape(const std::string& text);

}  // namespace nmpc
