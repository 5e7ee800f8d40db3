#include "src/suite_report.hpp"

#include <filesystem>

#include <fmt/format.h>

namespace nmpc {
namespace fs = std::filesystem;
using nlohmann::json;

std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (c < 0x20 && ch != '\t' && ch != '\n' && ch != '\r') {
          out += "\xEF\xBF\xBD";
        } else {
          out += ch;
        }
    }
  }
  return out;
}

namespace {

// A JUnit time: seconds with three decimals.
std::string Seconds(double s) { return fmt::format("{:.3f}", s); }

// The folder of a scenario file as a JUnit class name: what CI servers
// group the cases by.
std::string ClassName(const std::string& file) {
  const std::string folder = fs::path(file).parent_path().lexically_normal().string();
  return folder.empty() || folder == "." ? std::string("scenarios") : folder;
}

// A path segment of a URL: everything but the unreserved characters as %XX.
std::string UrlSegment(const std::string& text) {
  std::string out;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || ch == '-' || ch == '_' ||
        ch == '.' || ch == '~') {
      out += ch;
    } else {
      out += fmt::format("%{:02X}", c);
    }
  }
  return out;
}

// The run folder's path from OUT, as a relative URL.
std::string RunUrl(const SuiteCaseResult& c, const std::string& out_dir) {
  const fs::path rel = fs::path(c.out_dir).lexically_relative(out_dir);
  std::string url;
  for (const fs::path& part : rel) {
    if (!url.empty()) url += '/';
    url += UrlSegment(part.string());
  }
  return url;
}

std::string ValueText(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number()) return fmt::format("{:.6g}", v.get<double>());
  return v.dump();
}

std::string KindText(const json& e) {
  if (e["kind"] == "equal") return "==";
  return e["kind"] == "at_least" ? "≥" : "≤";
}

constexpr const char* kStyle = R"(
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #11661b; font-weight: bold; }
.fail { color: #b00020; font-weight: bold; }
tr.failed { background: #fde8ea; }
section { border-top: 2px solid #ddd; margin-top: 1.5em; }
figure { display: inline-block; margin: 0.5em 1em 0.5em 0; }
img, video { max-width: 48em; width: 100%; }
)";

}  // namespace

std::string SuiteJunitXml(const SuiteResult& result, const std::string& timestamp, const std::string& hostname) {
  const int tests = static_cast<int>(result.cases.size());
  const int failures = result.failed();
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x += fmt::format("<testsuites name=\"testbench suite\" tests=\"{}\" failures=\"{}\" errors=\"0\" time=\"{}\">\n",
                   tests, failures, Seconds(result.wall_s));
  x += fmt::format(
      "  <testsuite name=\"testbench suite\" tests=\"{}\" failures=\"{}\" errors=\"0\" skipped=\"0\" time=\"{}\" "
      "timestamp=\"{}\" hostname=\"{}\">\n",
      tests, failures, Seconds(result.wall_s), XmlEscape(timestamp), XmlEscape(hostname));
  for (const SuiteCaseResult& c : result.cases) {
    x += fmt::format("    <testcase name=\"{}\" classname=\"{}\" time=\"{}\">\n", XmlEscape(c.name),
                     XmlEscape(ClassName(c.file)), Seconds(c.wall_s));
    if (!c.pass) {
      const std::vector<std::string> failed = FailedExpectations(c.summary);
      std::string message = fmt::format("{} expectation{} failed", failed.size(), failed.size() == 1 ? "" : "s");
      std::string body;
      for (const std::string& f : failed) body += f + "\n";
      if (!failed.empty()) message += ": " + failed.front() + (failed.size() > 1 ? ", ..." : "");
      x += fmt::format("      <failure type=\"expectation\" message=\"{}\">{}</failure>\n", XmlEscape(message),
                       XmlEscape(body));
    }
    x += fmt::format("      <system-out>run folder: {}\nscenario file: {}\n</system-out>\n", XmlEscape(c.out_dir),
                     XmlEscape(c.file));
    x += "    </testcase>\n";
  }
  x += "  </testsuite>\n</testsuites>\n";
  return x;
}

std::string SuiteReportHtml(const SuiteResult& result, const std::string& out_dir, const std::string& timestamp) {
  const int total = static_cast<int>(result.cases.size());
  const int failed = result.failed();
  const std::string title = fmt::format("testbench suite: {} of {} passed", total - failed, total);
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += fmt::format("<title>{}</title>\n<style>{}</style>\n</head>\n<body>\n", XmlEscape(title), kStyle);
  h += fmt::format("<h1>{}</h1>\n", XmlEscape(title));
  h += fmt::format("<p>{} scenario{}, {} failed; {} s wall time; started {}.</p>\n", total, total == 1 ? "" : "s",
                   failed, Seconds(result.wall_s), XmlEscape(timestamp));
  h += "<table id=\"scenarios\">\n<thead><tr><th>scenario</th><th>verdict</th><th>failed expectations</th>"
       "<th>wall time (s)</th><th>files</th></tr></thead>\n<tbody>\n";
  for (size_t i = 0; i < result.cases.size(); ++i) {
    const SuiteCaseResult& c = result.cases[i];
    const std::string url = RunUrl(c, out_dir);
    std::string failures;
    for (const std::string& f : FailedExpectations(c.summary)) {
      if (!failures.empty()) failures += "<br>";
      failures += XmlEscape(f);
    }
    h += fmt::format(
        "<tr{}><td><a href=\"#case-{}\">{}</a></td><td class=\"{}\">{}</td><td>{}</td><td class=\"num\">{}</td>"
        "<td><a href=\"{}/log.csv\">log.csv</a> <a href=\"{}/summary.json\">summary.json</a></td></tr>\n",
        c.pass ? "" : " class=\"failed\"", i, XmlEscape(c.name), c.pass ? "pass" : "fail", c.pass ? "PASS" : "FAIL",
        failures, Seconds(c.wall_s), url, url);
  }
  h += "</tbody>\n</table>\n";
  for (size_t i = 0; i < result.cases.size(); ++i) {
    const SuiteCaseResult& c = result.cases[i];
    const std::string url = RunUrl(c, out_dir);
    h += fmt::format("<section id=\"case-{}\">\n<h2>{} <span class=\"{}\">{}</span></h2>\n", i, XmlEscape(c.name),
                     c.pass ? "pass" : "fail", c.pass ? "PASS" : "FAIL");
    h += fmt::format("<p>{}: run folder <a href=\"{}/\">{}</a>; <a href=\"{}/log.csv\">log.csv</a>, "
                     "<a href=\"{}/summary.json\">summary.json</a>, <a href=\"{}/scenario.yaml\">scenario.yaml</a>"
                     "</p>\n",
                     XmlEscape(c.file), url, XmlEscape(c.out_dir), url, url, url);
    h += "<table class=\"expectations\">\n<thead><tr><th>expectation</th><th>value</th><th></th><th>limit</th>"
         "<th>verdict</th></tr></thead>\n<tbody>\n";
    if (c.summary.contains("expectations")) {
      for (const json& e : c.summary["expectations"]) {
        const bool ok = e.value("pass", false);
        h += fmt::format("<tr{}><td>{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td>"
                         "<td class=\"{}\">{}</td></tr>\n",
                         ok ? "" : " class=\"failed\"", XmlEscape(e["name"].get<std::string>()),
                         XmlEscape(ValueText(e["value"])), KindText(e), XmlEscape(ValueText(e["limit"])),
                         ok ? "pass" : "fail", ok ? "ok" : "FAIL");
      }
    }
    h += "</tbody>\n</table>\n";
    if (c.figures) {
      for (const char* figure : {"response", "timing"}) {
        h += fmt::format("<figure><img src=\"{}/{}.png\" alt=\"{} of {}\"><figcaption>{}.png</figcaption></figure>\n",
                         url, figure, figure, XmlEscape(c.name), figure);
      }
    }
    if (c.video) {
      h += fmt::format("<p><video controls preload=\"metadata\" src=\"{}/video.mp4\"></video></p>\n", url);
    }
    h += "</section>\n";
  }
  h += "</body>\n</html>\n";
  return h;
}

}  // namespace nmpc
