#include "parse/yaml_document.hpp"

#include <yaml-cpp/eventhandler.h>

#include <sstream>
#include <vector>

namespace loopsim {

namespace {

// §5.1 c-printable: of the ASCII controls only TAB, LF and CR. yaml-cpp itself reads a NUL as the
// end of the stream (the rest of the file would be dropped without a word).
std::pair<int, std::string> control_character(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  int line = 1;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '\n') ++line;
    else if ((c < 0x20 && ch != '\t' && ch != '\r') || c == 0x7f)
      return {line, std::string("the control character \\x") + hex[c >> 4] + hex[c & 15] +
                        " is not allowed in YAML (YAML 1.2, section 5.1: only tab, line feed and carriage return)"};
  }
  return {0, {}};
}

// The first event of each document at depth 0: its root node, and whether that is a bare null.
class DocumentRoots final : public YAML::EventHandler {
 public:
  struct Root {
    YAML::Mark start, mark;
    bool seen = false, null = false;
  };
  std::vector<Root> roots;

  void OnDocumentStart(const YAML::Mark& m) override {
    roots.push_back({m, m});
    depth_ = 0;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { node(m, true); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { node(m, false); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t, const std::string&) override { node(m, false); }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    node(m, false);
    ++depth_;
  }
  void OnSequenceEnd() override { --depth_; }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    node(m, false);
    ++depth_;
  }
  void OnMapEnd() override { --depth_; }

 private:
  void node(const YAML::Mark& m, bool null) {
    if (depth_ != 0 || roots.empty() || roots.back().seen) return;
    roots.back().seen = true;
    roots.back().null = null;
    roots.back().mark = m;
  }
  int depth_ = 0;
};

int line_of(const YAML::Mark& m) { return m.line >= 0 ? m.line + 1 : 0; }

}  // namespace

YamlDocument read_yaml_document(const std::string& text) {
  YamlDocument doc;
  if (auto [line, problem] = control_character(text); line) {
    doc.line = line;
    doc.problem = std::move(problem);
    return doc;
  }
  try {
    // Three documents at most: two to know there is more than one, a third to tell a second
    // document from the first turn of the loop (a null root where the previous null root was).
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentRoots scan;
    while (scan.roots.size() < 3 && parser.HandleNextDocument(scan)) {
      const size_t n = scan.roots.size();
      if (n >= 2 && scan.roots[n - 1].null && scan.roots[n - 2].null && scan.roots[n - 1].mark.pos == scan.roots[n - 2].mark.pos) {
        const YAML::Mark& at = scan.roots[n - 1].mark;
        const auto pos = static_cast<size_t>(at.pos);
        doc.line = line_of(at);
        doc.problem = pos < text.size()
                          ? "YAML syntax: '" + std::string(1, text[pos]) + "' (column " + std::to_string(at.column + 1) +
                                ") cannot begin a value here"
                          : "YAML syntax: unexpected end of the text";
        return doc;
      }
    }
    if (scan.roots.size() >= 2) {
      doc.line = line_of(scan.roots[1].start);
      doc.problem = "a second YAML document begins here; the file must hold one";
      return doc;
    }
    doc.root = YAML::Load(text);  // the one document, now known to end
  } catch (const YAML::Exception& e) {
    doc.root = YAML::Node();
    doc.line = line_of(e.mark);
    doc.problem = "YAML syntax: " + e.msg;
  }
  return doc;
}

}  // namespace loopsim
