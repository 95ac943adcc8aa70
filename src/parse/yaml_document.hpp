// One YAML document from untrusted text, read with yaml-cpp 0.7 without its endless loop.
//
// yaml-cpp's SingleDocParser, given a token that cannot begin a node (a ',' in block context, a
// stray ']' or '}' after a document, …), reports a null node without consuming the token. Its
// YAML::LoadAll then calls HandleNextDocument again, gets the same null at the same place, and
// loops forever, allocating one null document per turn (yaml-cpp pull request 1319 fixes LoadAll
// upstream, after the 0.7 in Debian 12; tests/fuzz/fuzz_scene found shapes of it within seconds).
// loopsim never calls LoadAll: it reads the stream's documents itself, through the event interface,
// and treats a document that ends where it began without consuming anything as the syntax error it is.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace loopsim {

struct YamlDocument {
  YAML::Node root;       // the only document (Null for an empty stream or an empty document)
  int line = 0;          // 1-based line of `problem` (0: none, or no line known)
  std::string problem;   // empty when the text is one readable document
};

// The text's one document; `problem` set (root Null) when the text:
//  * holds a character a YAML 1.2 stream may not (§5.1: of the ASCII controls only TAB, LF, CR),
//    anywhere, comments and quoted scalars included;
//  * is not YAML (yaml-cpp's ParserException, or a token no node can begin with: see above);
//  * holds more than one document (the line of the second).
// Never loops, never throws.
YamlDocument read_yaml_document(const std::string& text);

}  // namespace loopsim
