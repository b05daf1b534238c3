#include "suggest.h"

#include <algorithm>

namespace fleetrhc::cli {

namespace {
int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::vector<std::string> LongOptionNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& name : option->get_lnames()) names.push_back("--" + name);
  }
  return names;
}
}  // namespace

std::string Nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  int best_distance = 3;  // at most 2 edits
  for (const std::string& c : candidates) {
    const int d = EditDistance(word, c);
    if (d < best_distance && 2 * d < static_cast<int>(word.size())) {
      best = c;
      best_distance = d;
    }
  }
  return best;
}

std::string SuggestFor(const CLI::App& app, int argc, const char* const* argv) {
  std::vector<std::string> commands;
  const CLI::App* given = nullptr;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    commands.push_back(sub->get_name());
  }
  for (int a = 1; a < argc; ++a) {
    const std::string word = argv[a];
    if (given == nullptr) {
      if (word.rfind('-', 0) == 0) continue;  // an option of the tool itself (--version)
      const auto it = std::find(commands.begin(), commands.end(), word);
      if (it != commands.end()) {
        given = app.get_subcommand(word);
        continue;
      }
      const std::string near = Nearest(word, commands);
      return near.empty() ? "" : "did you mean '" + near + "'? (fleetrhc --help lists the commands)";
    }
    if (word.rfind("--", 0) != 0 || word == "--") continue;
    const std::string name = word.substr(0, word.find('='));
    const std::vector<std::string> options = LongOptionNames(*given);
    if (std::find(options.begin(), options.end(), name) != options.end()) continue;
    const std::string near = Nearest(name, options);
    if (!near.empty()) {
      return "did you mean '" + near + "'? (fleetrhc " + given->get_name() +
             " --help lists its options)";
    }
  }
  return "";
}

}  // namespace fleetrhc::cli
