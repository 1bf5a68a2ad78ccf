#pragma once
// The report page: sections of headings, paragraphs, tables and pictures, written as one HTML
// file beside its pictures. Write() refuses a page that names a picture missing from the folder,
// so a page never points at nothing.
#include <string>
#include <vector>

namespace er {

class HtmlPage {
 public:
  explicit HtmlPage(std::string title) : title_(std::move(title)) {}
  void Heading(const std::string& text, int level = 2);
  // Plain text (escaped).
  void Paragraph(const std::string& text);
  // A table; cells are plain text (escaped). `highlight_row` (or -1) is drawn bold.
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
             int highlight_row = -1);
  // A picture file (relative to the page's folder) with a caption.
  void Image(const std::string& file, const std::string& caption, int width_px = 0);
  // Writes DIR/index.html atomically; throws er::Error when a referenced file is not in `dir`.
  void Write(const std::string& dir) const;

  const std::vector<std::string>& files() const { return files_; }
  std::string Html() const;

 private:
  std::string title_;
  std::string body_;
  std::vector<std::string> files_;
};

}  // namespace er
