#include "host/report/html_page.h"

#include <algorithm>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/status.h"
#include "host/report/svg_plot.h"

namespace er {

void HtmlPage::Heading(const std::string& text, int level) {
  const std::string h = "h" + std::to_string(std::clamp(level, 1, 4));
  body_ += "<" + h + ">" + XmlEscape(text) + "</" + h + ">\n";
}

void HtmlPage::Paragraph(const std::string& text) { body_ += "<p>" + XmlEscape(text) + "</p>\n"; }

void HtmlPage::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                     int highlight_row) {
  body_ += "<table>\n<tr>";
  for (const auto& h : header) body_ += "<th>" + XmlEscape(h) + "</th>";
  body_ += "</tr>\n";
  for (std::size_t r = 0; r < rows.size(); ++r) {
    body_ += static_cast<int>(r) == highlight_row ? "<tr class=\"this\">" : "<tr>";
    for (const auto& c : rows[r]) body_ += "<td>" + XmlEscape(c) + "</td>";
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlPage::Image(const std::string& file, const std::string& caption, int width_px) {
  files_.push_back(file);
  body_ += "<figure><img src=\"" + XmlEscape(file) + "\" alt=\"" + XmlEscape(caption) + "\"" +
           (width_px > 0 ? " width=\"" + std::to_string(width_px) + "\"" : std::string()) +
           "><figcaption>" + XmlEscape(caption) + "</figcaption></figure>\n";
}

std::string HtmlPage::Html() const {
  return "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + XmlEscape(title_) +
         "</title>\n<style>body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em}"
         "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
         "th{background:#eee}tr.this td{font-weight:bold;background:#fff6d5}figure{display:inline-block;"
         "margin:0.5em;vertical-align:top}figcaption{font-size:90%;color:#444;max-width:640px}"
         "img{max-width:100%;image-rendering:pixelated}</style></head><body>\n<h1>" +
         XmlEscape(title_) + "</h1>\n" + body_ + "</body></html>\n";
}

void HtmlPage::Write(const std::string& dir) const {
  for (const std::string& f : files_) {
    const std::filesystem::path p(f);
    if (p.is_absolute() || f.find("..") != std::string::npos)
      throw Error("report page: picture \"" + f + "\" is not a plain relative path");
    if (!std::filesystem::is_regular_file(std::filesystem::path(dir) / p))
      throw Error("report page: picture \"" + f + "\" is not in " + dir);
  }
  ThrowIfError(WriteFileAtomic((std::filesystem::path(dir) / "index.html").string(), Html()));
}

}  // namespace er
