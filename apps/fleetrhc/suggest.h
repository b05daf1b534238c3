// "Did you mean" for mistyped subcommands and options.
#ifndef FLEETRHC_APPS_SUGGEST_H_
#define FLEETRHC_APPS_SUGGEST_H_

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace fleetrhc::cli {

// The candidate nearest to `word` by edit distance, when it is near enough to be a typo (at
// most 2 edits, and fewer than half of the word's characters); empty otherwise.
std::string Nearest(const std::string& word, const std::vector<std::string>& candidates);

// After a parse error: "did you mean ...?" for the first argument that is neither a
// subcommand of `app` (in the subcommand's place) nor an option of the subcommand given,
// when one of those is near it; empty when nothing is.
std::string SuggestFor(const CLI::App& app, int argc, const char* const* argv);

}  // namespace fleetrhc::cli

#endif  // FLEETRHC_APPS_SUGGEST_H_
