// Small string helpers: edit distance for "did you mean", glob matching, trimming.
#pragma once

#include <string>
#include <vector>

namespace ngdf {

// Levenshtein distance.
int EditDistance(const std::string& a, const std::string& b);
// The candidate nearest to `word` by edit distance ("" when there are none).
std::string NearestWord(const std::string& word, const std::vector<std::string>& candidates);
// Shell-style glob (*, ?, [...]) on a whole string.
bool GlobMatch(const std::string& pattern, const std::string& text);
std::string Join(const std::vector<std::string>& pieces, const std::string& separator);
std::vector<std::string> Split(const std::string& text, char separator);
// True when `text` is well-formed UTF-8 (what JSON manifests and messages can hold).
bool IsValidUtf8(const std::string& text);
// `text` with every byte outside printable ASCII written as \xHH, for messages about names that
// are not valid UTF-8.
std::string EscapeBytes(const std::string& text);

// True when `name` can be one file name in a folder: not empty, not "." or "..", no '/' or NUL.
bool IsPlainFileName(const std::string& name);

}  // namespace ngdf
