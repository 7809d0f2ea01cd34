// --out DIR/index.html of `stereocal regress`: one self-contained page in the report's style
// (report/make_report.py): the gate's verdict, the changed metrics, per case the metric table per
// mask and the colour-mapped disparity and error of its first frame.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/atomic_file.h"
#include "core/version.h"
#include "eval/regress.h"

namespace stereocal::eval {

namespace fs = std::filesystem;

namespace {

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      case '\'':
        o += "&#39;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// RFC 4648 base64 for the inline images; OpenCV has no public encoder and the page must be one
// file.
std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string InlinePng(const std::string& path, const std::string& alt) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "<p>(no image)</p>";
  std::ostringstream buf;
  buf << f.rdbuf();
  return "<img alt=\"" + Escape(alt) + "\" src=\"data:image/png;base64," + Base64(buf.str()) +
         "\"/>";
}

std::string Fmt(double v, int prec) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

std::string StatusSpan(const std::string& status) {
  const bool bad = status == "worse" || status == "error";
  return "<b class='" + std::string(bad ? "fail" : "pass") + "'>" + Escape(status) + "</b>";
}

std::string ChangeTable(const char* title, const std::vector<RegressChange>& changes) {
  if (changes.empty()) return "";
  std::string h = "<h2>" + std::string(title) +
                  "</h2><table><tr><th>case</th><th>mask</th><th>metric</th><th>old</th>"
                  "<th>new</th><th>tolerance</th></tr>";
  for (const auto& c : changes)
    h += "<tr><td>" + Escape(c.case_name) + "</td><td>" + Escape(c.mask) + "</td><td>" +
         Escape(c.metric) + "</td><td>" + Fmt(c.old_value, 4) + "</td><td>" + Fmt(c.new_value, 4) +
         "</td><td>" + Fmt(c.tolerance, 3) + "</td></tr>";
  return h + "</table>";
}

std::string CaseSection(const std::string& out_dir, const RegressCase& spec,
                        const RegressCaseResult& c) {
  std::string h = "<h2>" + Escape(c.name) + " " + StatusSpan(c.status) + "</h2><p>";
  if (spec.is_session)
    h += "session " +
         Escape(spec.session.dir.empty()
                    ? spec.session.preset + " seed " + std::to_string(spec.session.seed) + ", " +
                          std::to_string(spec.session.frames) + " pairs"
                    : spec.session.dir) +
         ", calibration " + Escape(spec.calibration);
  else
    h += "pair " + Escape(fs::path(spec.left).filename().string()) + " / " +
         Escape(fs::path(spec.right).filename().string()) + ", ground truth " +
         Escape(fs::path(spec.gt).filename().string());
  h += "; SGBM numDisparities " + std::to_string(spec.sgbm.num_disparities) + ", blockSize " +
       std::to_string(spec.sgbm.block_size) + ", mode " + Escape(spec.sgbm.mode) + "; " +
       Fmt(c.seconds, 1) + " s</p>";
  if (!c.error.empty()) return h + "<p class='fail'>" + Escape(c.error) + "</p>";
  if (c.metrics.empty()) return h;
  h += "<table><tr><th>mask</th>";
  for (const auto& [metric, v] : c.metrics.front().second) h += "<th>" + Escape(metric) + "</th>";
  h += "</tr>";
  for (const auto& [mask, metrics] : c.metrics) {
    h += "<tr><td>" + Escape(mask) + "</td>";
    for (const auto& [metric, value] : metrics)
      h += "<td>" + Fmt(value, metric.back() == 'm' ? 3 : 2) + "</td>";
    h += "</tr>";
  }
  h += "</table><div class='row'>";
  const std::string dir = out_dir + "/cases/" + c.name;
  h += "<figure>" + InlinePng(dir + "/disparity.png", c.name + " disparity") +
       "<figcaption>disparity (turbo, 0 to the largest true disparity; no estimate "
       "black)</figcaption></figure>";
  h += "<figure>" + InlinePng(dir + "/error.png", c.name + " error") +
       "<figcaption>|d - d_gt| (turbo, 0-4 px; no ground truth black, no estimate "
       "white)</figcaption></figure>";
  return h + "</div>";
}

}  // namespace

void WriteRegressHtml(const std::string& path, const RegressSuite& suite, const RegressResult& r) {
  const std::string out_dir = fs::path(path).parent_path().string();
  std::string body =
      "<h1>stereocal regress: " + Escape(fs::path(suite.path).filename().string()) + "</h1>";
  body += "<p>stereocal " + Escape(SoftwareVersion()) + " (" + Escape(SoftwareGit()) + "); " +
          std::to_string(r.cases.size()) + " cases in " + Fmt(r.wall_seconds, 1) +
          " s; overall: <b class='" + (r.pass() ? "pass'>pass" : "fail'>FAIL") + "</b>; " +
          Escape(r.baseline_note) + "</p>";
  body += "<table><tr><th>case</th><th>status</th><th>seconds</th></tr>";
  for (const auto& c : r.cases)
    body += "<tr><td>" + Escape(c.name) + "</td><td>" + StatusSpan(c.status) + "</td><td>" +
            Fmt(c.seconds, 1) + "</td></tr>";
  body += "</table>";
  body += ChangeTable("Worse than the baseline", r.worse);
  body += ChangeTable("Better than the baseline (record with --update)", r.better);
  body += ChangeTable("Not recorded (worse; --update --force)", r.refused);
  body +=
      "<p>Masks: all = every ground-truth pixel (no estimate counts as bad), nonocc = the given "
      "mask, textured = "
      "ground truth with local texture in the columns SGBM searches, target = the target boat's "
      "pixels. "
      "Definitions: docs/evaluation-notes.md.</p>";
  for (size_t i = 0; i < r.cases.size(); ++i)
    body += CaseSection(out_dir, suite.cases[i], r.cases[i]);
  // Same style sheet as report/make_report.py.
  const std::string style =
      "body{font-family:sans-serif;margin:20px;max-width:1350px} "
      "table{border-collapse:collapse;margin:8px 0}"
      "td,th{border:1px solid #bbb;padding:3px 6px;font-size:12px;text-align:right}"
      "th{background:#eee} td:first-child{text-align:left} .fail{color:#c00;font-weight:bold}"
      ".pass{color:#070} .row{display:flex;flex-wrap:wrap;gap:8px} img{max-width:100%} "
      "figure{margin:0;max-width:49%}";
  WriteFileAtomic(path,
                  "<!DOCTYPE html><html><head><meta charset='utf-8'><title>stereocal "
                  "regress</title><style>" +
                      style + "</style></head><body>" + body + "</body></html>\n");
}

}  // namespace stereocal::eval
